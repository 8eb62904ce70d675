"""Rewriting formulas and terms without evaluating them: substituting terms for variables, deciding
equalities between action terms and folding true/false through the connectives, unfolding
conditional terms and definitions into cases (dropping the cases of value 0), and telling whether
an expression reads no fluent or belief (then its value is the same in every world).

The grounded model (``ground.py``) uses these to specialise an axiom to one action before solving it.
"""

from __future__ import annotations

from .. import core as C

_TRUE = C.Const(True)
_FALSE = C.Const(False)
_MAX_CASES = 256


# ---------------------------------------------------------------- rewriting


def substitute(e: C.Expr, sub: dict[C.VarInfo, C.Expr]) -> C.Expr:
    """``e`` with the variables of ``sub`` replaced (variables are distinct objects: no capture)."""
    if isinstance(e, C.Var):
        return sub.get(e.var, e)
    if not sub or not (C.free_vars(e) & sub.keys()):
        return e
    return C.map_children(e, lambda c: substitute(c, sub))


def rigid(e: C.Expr, seen: set[int] | None = None) -> bool:
    """Whether ``e`` reads no fluent and no belief, in itself or in a definition it calls: its value
    is the same in every world."""
    if isinstance(e, (C.Atom, C.FluentValue, C.Mapped, C.Know, C.Bel, C.Expect)):
        return False
    if isinstance(e, C.DefCall):
        seen = set() if seen is None else seen
        if id(e.defn) not in seen:
            seen.add(id(e.defn))
            if e.defn.body is None or not rigid(e.defn.body, seen):
                return False
    return all(rigid(c, seen) for c in C.children(e))


def _is(e: C.Expr, v: bool) -> bool:
    return isinstance(e, C.Const) and e.value is v


def simplify(e: C.Expr) -> C.Expr:
    """Decide equalities between action terms, and fold true/false through the connectives."""
    match e:
        case C.Cmp(op, C.ActionTerm(a1, xs), C.ActionTerm(a2, ys)) if op in ("=", "!="):
            if a1 is not a2 or len(xs) != len(ys):
                same: C.Expr = _FALSE
            else:
                same = simplify(C.AndF(tuple(C.Cmp("=", x, y, e.span) for x, y in zip(xs, ys)), e.span))
            return same if op == "=" else simplify(C.NotF(same, e.span))
        case C.AndF(parts):
            out: list[C.Expr] = []
            for p in parts:
                q = simplify(p)
                if _is(q, False):
                    return _FALSE
                if _is(q, True):
                    continue
                out.extend(q.parts if isinstance(q, C.AndF) else (q,))
            if not out:
                return _TRUE
            return out[0] if len(out) == 1 else C.AndF(tuple(out), e.span)
        case C.OrF(parts):
            out = []
            for p in parts:
                q = simplify(p)
                if _is(q, True):
                    return _TRUE
                if _is(q, False):
                    continue
                out.extend(q.parts if isinstance(q, C.OrF) else (q,))
            if not out:
                return _FALSE
            return out[0] if len(out) == 1 else C.OrF(tuple(out), e.span)
        case C.NotF(a):
            q = simplify(a)
            if isinstance(q, C.Const) and isinstance(q.value, bool):
                return C.Const(not q.value)
            return C.NotF(q, e.span)
        case C.Exists(vs, body):
            q = simplify(body)
            if isinstance(q, C.Const) and isinstance(q.value, bool):
                return q  # (sorts are never empty)
            return _one_point(vs, q, e.span)
        case C.IffF(a, b):
            return C.IffF(simplify(a), simplify(b), e.span)
    return e


def _one_point(vs: tuple[C.VarInfo, ...], body: C.Expr, span: object) -> C.Expr:
    """``exists z (z = t & phi)`` is ``phi[z := t]`` when t is a variable: the solver then binds the
    outer variable directly. (Dropping z's sort can only admit more solutions: candidates, checked.)"""
    parts = body.parts if isinstance(body, C.AndF) else (body,)
    for i, p in enumerate(parts):
        if isinstance(p, C.Cmp) and p.op == "=":
            for x, y in ((p.left, p.right), (p.right, p.left)):
                if isinstance(x, C.Var) and x.var in vs and isinstance(y, C.Var) and y.var not in vs:
                    rest = parts[:i] + parts[i + 1 :]
                    inner = simplify(substitute(C.AndF(rest, body.span) if rest else _TRUE, {x.var: y}))
                    left = tuple(v for v in vs if v is not x.var)
                    return simplify(C.Exists(left, inner, span)) if left else inner  # type: ignore[arg-type]
    return C.Exists(vs, body, span)  # type: ignore[arg-type]


def cases(t: C.Expr) -> list[tuple[tuple[C.Expr, ...], C.Expr]] | None:
    """A term as its cases: (conditions, term without conditional terms or definitions). None when
    there would be too many."""
    match t:
        case C.IfTerm(branches, otherwise):
            out: list[tuple[tuple[C.Expr, ...], C.Expr]] = []
            before: tuple[C.Expr, ...] = ()
            for c, v in (*branches, (None, otherwise)):
                sub = cases(v)
                if sub is None:
                    return None
                here = before + ((c,) if c is not None else ())
                out.extend((here + cs, x) for cs, x in sub)
                if c is not None:
                    before = before + (C.NotF(c, c.span),)
            return out if len(out) <= _MAX_CASES else None
        case C.DefCall(defn, args) if defn.body is not None and not C.mentions_fluents(defn.body):
            return cases(substitute(defn.body, dict(zip(defn.params, args))))
        case C.Arith(op, a, b):
            ca, cb = cases(a), cases(b)
            if ca is None or cb is None or len(ca) * len(cb) > _MAX_CASES:
                return None
            return [(c1 + c2, _arith(op, x, y, t.span)) for c1, x in ca for c2, y in cb]
        case C.Negate(a):
            ca = cases(a)
            return None if ca is None else [(c, C.Negate(x, t.span)) for c, x in ca]
    return [((), t)]


def _arith(op: str, x: C.Expr, y: C.Expr, span: object) -> C.Expr:
    if op == "*" and (_zero(x) or _zero(y)):
        return C.Const(0)
    return C.Arith(op, x, y, span)  # type: ignore[arg-type]


def _zero(e: C.Expr) -> bool:
    return isinstance(e, C.Const) and not isinstance(e.value, bool) and e.value == 0


def positive_cases(f: C.Expr, u: C.VarInfo) -> C.Expr:
    """``f`` with every ``u = term`` unfolded into its cases, the cases that make u 0 dropped: true
    for at least every solution with u > 0."""
    match f:
        case C.Cmp("=", a, b):
            for x, y in ((a, b), (b, a)):
                if isinstance(x, C.Var) and x.var is u and u not in C.free_vars(y):
                    cs = cases(y)
                    if cs is None:
                        return f
                    alts = [
                        C.AndF((*conds, C.Cmp("=", x, term, f.span)), f.span) for conds, term in cs if not _zero(term)
                    ]
                    return simplify(C.OrF(tuple(alts), f.span))
            return f
        case C.AndF(parts):
            return C.AndF(tuple(positive_cases(p, u) for p in parts), f.span)
        case C.OrF(parts):
            return C.OrF(tuple(positive_cases(p, u) for p in parts), f.span)
        case C.Exists(vs, body):
            return C.Exists(vs, positive_cases(body, u), f.span)
    return f


__all__ = ["cases", "positive_cases", "rigid", "simplify", "substitute"]
