"""Syntax trees back to text, in the paper's notation, for ``dsctl show``.

The printer's contract is that what it prints parses back to the same tree (spans aside):
``parse(format_file(t)) == t`` for every tree the parser produces. It therefore parenthesises by the
grammar's precedence (loosest first: if-then-else term, ≡ (left-associative), ⊃ (right-associative),
∨, ∧, ¬ and quantifiers, comparisons, + -, * /, unary minus) and prints quantifier bodies in
parentheses, since a quantifier binds only the next unit. Comments are not kept.
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction
from typing import assert_never

from . import syntax as S

__all__ = ["format_expr", "format_program", "format_file", "format_trace_actions"]

# Lines longer than this are broken where the layout allows (before ∨ in axioms, between
# alternatives of an initial belief, between the statements of a program).
WIDTH = 100
INDENT = "  "

# ---------------------------------------------------------------- expressions

# Precedence levels, loosest first. A subexpression is parenthesised when its level is below the
# level its position requires.
_COND, _IFF, _IMPLIES, _OR, _AND, _UNARY, _CMP, _SUM, _PRODUCT, _FACTOR, _PRIMARY = range(11)

_CMP_SYMBOL = {"=": "=", "!=": "≠", "<": "<", "<=": "≤", ">": ">", ">=": "≥"}
_QUANT_SYMBOL = {"exists": "∃", "forall": "∀"}


def _decimal(value: int | Fraction) -> str:
    """A number as a literal the lexer reads back to the same value, where one exists."""
    if isinstance(value, int) or value.denominator == 1:
        return str(int(value))
    sign = "-" if value < 0 else ""
    num, den = abs(value.numerator), value.denominator
    twos = fives = 0
    d = den
    while d % 2 == 0:
        d //= 2
        twos += 1
    while d % 5 == 0:
        d //= 5
        fives += 1
    if d != 1:  # no finite decimal: print the quotient (it parses as a division, not a literal)
        return f"{sign}{num}/{den}"
    digits = max(twos, fives)
    scaled = num * 10**digits // den
    whole, frac = divmod(scaled, 10**digits)
    return f"{sign}{whole}.{frac:0{digits}d}"


def _num_text(n: S.Num) -> str:
    return n.text if n.text else _decimal(n.value)


def _level(e: S.Expr) -> int:
    if isinstance(e, S.Cond):
        return _COND
    if isinstance(e, S.Iff):
        return _IFF
    if isinstance(e, S.Implies):
        return _IMPLIES
    if isinstance(e, S.Or):
        return _OR
    if isinstance(e, S.And):
        return _AND
    if isinstance(e, (S.Not, S.Quant)):
        return _UNARY
    if isinstance(e, S.Compare):
        return _CMP
    if isinstance(e, S.BinOp):
        return _SUM if e.op in ("+", "-") else _PRODUCT
    if isinstance(e, S.Neg):
        return _FACTOR
    if isinstance(e, S.Num):
        text = _num_text(e)
        if "/" in text:  # a fraction with no decimal form prints as a division
            return _PRODUCT
        return _FACTOR if text.startswith("-") else _PRIMARY
    return _PRIMARY


def _vars(vs: Iterable[S.VarDecl]) -> str:
    return ", ".join(v.name if v.sort is None else f"{v.name}: {v.sort}" for v in vs)


def _args(args: Iterable[S.Expr]) -> str:
    return ", ".join(_expr(a, _COND) for a in args)


def _expr(e: S.Expr, ctx: int) -> str:
    """``e`` printed in a position that requires precedence level ``ctx``."""
    text = _expr_bare(e)
    return f"({text})" if _level(e) < ctx else text


def _expr_bare(e: S.Expr) -> str:
    if isinstance(e, S.Name):
        return e.id
    if isinstance(e, S.Num):
        return _num_text(e)
    if isinstance(e, S.Bool):
        return "true" if e.value else "false"
    if isinstance(e, S.App):
        return f"{e.name}({_args(e.args)})"
    if isinstance(e, S.Neg):
        return "-" + _expr(e.arg, _FACTOR)
    if isinstance(e, S.BinOp):
        level = _SUM if e.op in ("+", "-") else _PRODUCT
        return f"{_expr(e.left, level)} {e.op} {_expr(e.right, level + 1)}"
    if isinstance(e, S.Compare):
        return f"{_expr(e.left, _SUM)} {_CMP_SYMBOL.get(e.op, e.op)} {_expr(e.right, _SUM)}"
    if isinstance(e, S.Not):
        return "¬" + _expr(e.arg, _UNARY)
    if isinstance(e, S.And):
        return " ∧ ".join(_expr(p, _UNARY) for p in e.parts)
    if isinstance(e, S.Or):
        return " ∨ ".join(_expr(p, _AND) for p in e.parts)
    if isinstance(e, S.Implies):
        return f"{_expr(e.left, _OR)} ⊃ {_expr(e.right, _IMPLIES)}"
    if isinstance(e, S.Iff):
        return f"{_expr(e.left, _IFF)} ≡ {_expr(e.right, _IMPLIES)}"
    if isinstance(e, S.Quant):
        # Always parenthesised: a quantifier binds only the next unit.
        return f"{_QUANT_SYMBOL[e.kind]}{_vars(e.vars)} ({_expr(e.body, _COND)})"
    if isinstance(e, S.Cond):
        # Nested conditionals in condition and then positions are parenthesised for the reader;
        # the grammar would take them bare too. The else branch extends to the right as far as it can.
        out = []
        for i, (cond, then) in enumerate(e.branches):
            out.append(f"{'if' if i == 0 else 'elif'} {_expr(cond, _IFF)} then {_expr(then, _IFF)}")
        out.append(f"else {_expr(e.otherwise, _COND)}")
        return " ".join(out)
    assert_never(e)


def format_expr(e: S.Expr) -> str:
    """An expression (term or formula) on one line, as it would stand on its own."""
    return _expr(e, _COND)


def _iff_broken(prefix: str, left: S.Expr, right: S.Expr) -> str:
    """``prefix left ≡ right``, broken before each top-level ∨ of ``right`` when it is too long."""
    one = prefix + format_expr(S.Iff(left, right))
    if len(one) <= WIDTH or not isinstance(right, S.Or):
        return one
    head = prefix + _expr(left, _IFF) + " ≡ "
    pad = " " * (len(head) - 2)
    parts = [_expr(p, _AND) for p in right.parts]
    return head + f"\n{pad}∨ ".join(parts)


# ---------------------------------------------------------------- programs

# Program levels: choice, sequence, statement (star, pi), primary.
_P_CHOICE, _P_SEQ, _P_STMT, _P_PRIMARY = range(4)


def _prog_level(p: S.Program) -> int:
    if isinstance(p, S.Choice):
        return _P_CHOICE
    if isinstance(p, S.Seq):
        return _P_SEQ
    if isinstance(p, (S.Star, S.Pi)):
        return _P_STMT
    return _P_PRIMARY


def _paren_block(p: S.Program, ind: str) -> str:
    """``(`` the program as a block on its own lines ``)``."""
    inner = ind + INDENT
    return "(\n" + inner + _block(p, inner) + "\n" + ind + ")"


def _block(p: S.Program, ind: str) -> str:
    """A program where a statement list may stand (a body, a branch, a whole program): one
    statement a line. Lines after the first start with ``ind``; the first is placed by the caller."""
    if isinstance(p, S.Seq):
        return f";\n{ind}".join(_prog(q, _P_STMT, ind) for q in p.parts)
    if isinstance(p, S.Choice):
        inline = _prog_inline(p, ind)
        if inline is not None:
            return inline
        inner = ind + INDENT
        alts = [_block(q, inner) for q in p.parts]
        return "(\n" + inner + f"\n{ind}|\n{inner}".join(alts) + "\n" + ind + ")"
    return _prog(p, _P_CHOICE, ind)


def _prog(p: S.Program, ctx: int, ind: str) -> str:
    """``p`` printed in a position that requires program level ``ctx``; lines after the first
    start with ``ind``."""
    if _prog_level(p) < ctx:
        inline = _prog_inline(p, ind)
        if inline is not None:
            return f"({inline})"
        # a choice's block form has its own parentheses
        return _block(p, ind) if isinstance(p, S.Choice) else _paren_block(p, ind)
    if isinstance(p, (S.Seq, S.Choice)):
        inline = _prog_inline(p, ind)
        return inline if inline is not None else _block(p, ind)
    if isinstance(p, S.Nil):
        return "nil"
    if isinstance(p, S.Test):
        return f"?({format_expr(p.cond)})"
    if isinstance(p, S.Call):
        return f"{p.name}({_args(p.args)})"
    if isinstance(p, S.Star):
        return _prog(p.body, _P_PRIMARY, ind) + "*"
    if isinstance(p, S.Pi):
        return f"π {_vars(p.vars)}. {_prog(p.body, _P_STMT, ind)}"
    inner = ind + INDENT
    if isinstance(p, S.While):
        return f"while {_expr(p.cond, _IFF)} do\n{inner}{_block(p.body, inner)}\n{ind}done"
    if isinstance(p, S.If):
        out = []
        for i, (cond, body) in enumerate(p.branches):
            out.append(f"{'if' if i == 0 else 'elif'} {_expr(cond, _IFF)} then\n{inner}{_block(body, inner)}\n{ind}")
        if p.otherwise is not None:
            out.append(f"else\n{inner}{_block(p.otherwise, inner)}\n{ind}")
        return "".join(out) + "fi"
    assert_never(p)


def _prog_inline(p: S.Program, ind: str) -> str | None:
    """A sequence or choice on one line, if it fits and none of its parts needs more than one."""
    if isinstance(p, S.Seq):
        parts = [_prog(q, _P_STMT, ind) for q in p.parts]
        sep = "; "
    elif isinstance(p, S.Choice):
        parts = [_prog(q, _P_SEQ, ind) for q in p.parts]
        sep = " | "
    else:
        text = _prog(p, _P_CHOICE, ind)
        return None if "\n" in text else text
    text = sep.join(parts)
    if "\n" in text or len(ind) + len(text) > WIDTH:
        return None
    return text


def format_program(p: S.Program, indent: int = 0) -> str:
    """A program laid out one statement a line, with while and if bodies indented on their own lines.
    Every line starts with ``indent`` spaces."""
    ind = " " * indent
    return ind + _block(p, ind)


# ---------------------------------------------------------------- theories, programs, mappings, traces


def _sort_value(v: str | int | Fraction) -> str:
    return v if isinstance(v, str) else _decimal(v)


def _sort_body(b: S.SortBody) -> str:
    if isinstance(b, S.RangeSort):
        return f"{b.lo}..{b.hi}"
    if isinstance(b, S.EnumSort):
        return "{" + ", ".join(_sort_value(v) for v in b.values) + "}"
    if isinstance(b, S.AliasSort):
        return b.target
    assert_never(b)


def _param(p: S.Param) -> str:
    text = p.sort if p.name is None else f"{p.name}: {p.sort}"
    return "nature " + text if p.nature else text


def _params(ps: Iterable[S.Param]) -> str:
    ps = tuple(ps)
    return "(" + ", ".join(_param(p) for p in ps) + ")" if ps else ""


def _generators(gs: Iterable[S.Generator]) -> str:
    return "".join(f" for {g.var} in {_sort_body(g.domain)}" for g in gs)


def _alternative(a: S.Alternative, weighted: bool) -> str:
    text = format_expr(a.formula) + _generators(a.generators)
    if weighted:
        weight = a.weight if a.weight is not None else S.Num(1, "1")
        text = f"{_expr(weight, _IFF)}: {text}"
    return text


def _initially(item: S.Initially) -> str:
    alts = item.alternatives
    if item.kind == "known" and len(alts) == 1 and not alts[0].generators and alts[0].weight is None:
        return f"initially {format_expr(alts[0].formula)};"
    weighted = item.kind == "weighted"
    opener = "initially {" if weighted else "initially uniform {"
    texts = [_alternative(a, weighted) for a in alts]
    one = opener + ", ".join(texts) + "};"
    if len(one) <= WIDTH:
        return one
    return opener + "\n" + ",\n".join(INDENT + t for t in texts) + "\n};"


def _theory_item(item: S.TheoryItem) -> str:
    if isinstance(item, S.SortDecl):
        return f"sort {item.name} = {_sort_body(item.body)};"
    if isinstance(item, S.FluentDecl):
        result = f": {item.result}" if item.result is not None else ""
        return f"fluent {item.name}{_params(item.params)}{result};"
    if isinstance(item, S.ActionDecl):
        return f"action {item.name}{_params(item.params)};"
    if isinstance(item, S.DefDecl):
        params = "(" + ", ".join(item.params) + ")" if item.params else ""
        return f"def {item.name}{params} := {format_expr(item.body)};"
    if isinstance(item, S.SuccessorStateAxiom):
        return _iff_broken(f"□[{item.action_var}] ", item.head, item.body) + ";"
    if isinstance(item, S.PreconditionAxiom):
        return _iff_broken("□", S.App("Poss", (S.Name(item.action_var),)), item.body) + ";"
    if isinstance(item, S.LikelihoodAxiom):
        head = S.App("l", (S.Name(item.action_var), S.Name(item.value_var)))
        return _iff_broken("□", head, item.body) + ";"
    if isinstance(item, S.OIAxiom):
        head = S.App("oi", (S.Name(item.action_var), S.Name(item.other_var)))
        return _iff_broken("□", head, item.body) + ";"
    if isinstance(item, S.LikelihoodEquation):
        return format_expr(S.Compare("=", S.App("l", (item.action,)), item.value)) + ";"
    if isinstance(item, S.Initially):
        return _initially(item)
    if isinstance(item, S.BadAxiom):
        return format_expr(item.expr) + ";"
    assert_never(item)


# Consecutive declarations of one kind stay together; anything else is set apart by a blank line.
_GROUPED = (S.SortDecl, S.FluentDecl, S.ActionDecl, S.DefDecl)


def _theory(tree: S.TheoryFile) -> str:
    lines: list[str] = []
    prev: S.TheoryItem | None = None
    for item in tree.items:
        if prev is not None and not (type(item) is type(prev) and isinstance(item, _GROUPED)):
            lines.append("")
        lines.append(_theory_item(item))
        prev = item
    return "\n".join(lines)


def _directive(d: S.Directive) -> str:
    return f'{d.kind} "{d.target}";'


def _signature(name: str, params: tuple[S.VarDecl, ...], always_parens: bool) -> str:
    if params or always_parens:
        return f"{name}({_vars(params)})"
    return name


def _sections(sections: Iterable[list[str]]) -> str:
    return "\n\n".join("\n".join(s) for s in sections if s)


def _program_file(tree: S.ProgramFile) -> str:
    procs = []
    for proc in tree.procs:
        body = format_program(proc.body, len(INDENT))
        procs.append(f"proc {_signature(proc.name, proc.params, True)}\n{body}\nend")
    main = [format_program(tree.main)] if tree.main is not None else []
    return _sections([[_directive(d) for d in tree.directives], ["\n\n".join(procs)] if procs else [], main])


def _mapping_file(tree: S.MappingFile) -> str:
    fluents = [f"fluent {_signature(m.name, m.params, False)} ↦ {format_expr(m.formula)};" for m in tree.fluents]
    actions = []
    for m in tree.actions:
        head = f"action {_signature(m.name, m.params, False)} ↦"
        body = format_program(m.program)
        if "\n" in body or len(head) + 1 + len(body) > WIDTH:
            body = "\n" + format_program(m.program, len(INDENT))
        else:
            body = " " + body
        # The ';' is optional after a mapped program; it reads as the end of the entry.
        actions.append(head + body + ";")
    return _sections([[_directive(d) for d in tree.directives], fluents, ["\n\n".join(actions)] if actions else []])


def _trace_value(v: int | Fraction | str) -> str:
    return v if isinstance(v, str) else _decimal(v)


def _trace_action(a: S.TraceAction) -> str:
    return f"{a.name}({', '.join(_trace_value(v) for v in a.args)})"


def format_trace_actions(actions: Iterable[S.TraceAction]) -> str:
    """A trace in the paper's notation, on one line: ``⟨sonar(3), move(-1, 0)⟩``."""
    return "⟨" + ", ".join(_trace_action(a) for a in actions) + "⟩"


def _trace_file(tree: S.TraceFile) -> str:
    """A trace broken after a comma where a line would grow longer than ``WIDTH``."""
    lines: list[str] = []
    line = "⟨"
    for i, a in enumerate(tree.actions):
        item = _trace_action(a) + ("," if i < len(tree.actions) - 1 else "")
        if len(line) > 1 and len(line) + 1 + len(item) > WIDTH:
            lines.append(line)
            line = " " + item
        else:
            line += (" " if len(line) > 1 else "") + item
    lines.append(line + "⟩")
    return "\n".join(lines)


def format_file(tree: S.SourceFile) -> str:
    """A whole file (theory, program, mapping or trace), ending in a newline unless empty."""
    if isinstance(tree, S.TheoryFile):
        text = _theory(tree)
    elif isinstance(tree, S.ProgramFile):
        text = _program_file(tree)
    elif isinstance(tree, S.MappingFile):
        text = _mapping_file(tree)
    elif isinstance(tree, S.TraceFile):
        text = _trace_file(tree)
    else:
        assert_never(tree)
    return text + "\n" if text else text
