"""Lark trees to syntax nodes, first part: positions, and the expressions (terms and formulas) that
every language shares. A positional transformer that flattens what grouping does not change."""

from __future__ import annotations

from typing import Any

from lark import Token, Transformer, v_args

from ...diagnostics import Diagnostic, warning
from ...numbers import Rational, decimal_of
from .. import syntax as S


def span_of(path: str, meta: Any) -> S.Span | None:
    if getattr(meta, "empty", True):
        return None
    return S.Span(path, meta.line, meta.column, meta.end_line, meta.end_column, meta.start_pos, meta.end_pos)


def token_span(path: str, tok: Token) -> S.Span:
    return S.Span(
        path,
        tok.line or 1,
        tok.column or 1,
        tok.end_line or tok.line or 1,
        tok.end_column or (tok.column or 1) + len(tok),
        tok.start_pos or 0,
        tok.end_pos or 0,
    )


def read_number(text: str) -> int | Rational:
    """A number literal exactly, however many digits (the parser refuses more than MAX_LITERAL_DIGITS)."""
    return decimal_of(text)


def is_minus(tok: Any) -> bool:
    return isinstance(tok, Token) and tok.type == "MINUS"


def flatten(kind: type, items: list[Any]) -> tuple[Any, ...]:
    out: list[Any] = []
    for c in items:
        out.extend(c.parts if isinstance(c, kind) else [c])  # type: ignore[attr-defined]
    return tuple(out)


def join_spans(a: S.Span | None, b: S.Span | None) -> S.Span | None:
    if a is None or b is None:
        return a or b
    return S.Span(a.path, a.line, a.column, b.end_line, b.end_column, a.start, b.end)


_CMP = {"≠": "!=", "≤": "<=", "≥": ">="}


def cmp_op(op: str) -> str:
    return _CMP.get(op, op)


class ExprBuilder(Transformer):
    """Builds the syntax nodes of expressions bottom-up; ``diagnostics`` collects the warnings that
    parsing can see. :class:`dsctl.lang.parse.builder.Builder` adds programs and files."""

    def __init__(self, path: str):
        super().__init__()
        self.path = path
        self.diagnostics: list[Diagnostic] = []

    def _s(self, meta: Any) -> S.Span | None:
        return span_of(self.path, meta)

    # -- expressions
    @v_args(meta=True)
    def cond_expr(self, meta: Any, ch: list[Any]) -> S.Cond:
        branches = [(ch[0], ch[1])] + [b for b in ch[2:-1]]
        return S.Cond(tuple(branches), ch[-1], span=self._s(meta))

    def cond_elif(self, ch: list[Any]) -> tuple[Any, Any]:
        return (ch[0], ch[1])

    @v_args(meta=True)
    def iff(self, meta: Any, ch: list[Any]) -> S.Iff:
        return S.Iff(ch[0], ch[2], span=self._s(meta))

    @v_args(meta=True)
    def implies(self, meta: Any, ch: list[Any]) -> S.Implies:
        return S.Implies(ch[0], ch[2], span=self._s(meta))

    # And, Or, Seq and Choice are flattened: grouping does not change their meaning.
    @v_args(meta=True)
    def disj(self, meta: Any, ch: list[Any]) -> S.Or:
        return S.Or(flatten(S.Or, ch[0::2]), span=self._s(meta))

    @v_args(meta=True)
    def conj(self, meta: Any, ch: list[Any]) -> S.And:
        return S.And(flatten(S.And, ch[0::2]), span=self._s(meta))

    @v_args(meta=True)
    def not_(self, meta: Any, ch: list[Any]) -> S.Not:
        return S.Not(ch[1], span=self._s(meta))

    def _quant(self, kind: str, meta: Any, ch: list[Any]) -> S.Quant:
        return S.Quant(kind, ch[0], ch[1], span=self._s(meta))

    @v_args(meta=True)
    def exists(self, meta: Any, ch: list[Any]) -> S.Quant:
        return self._quant("exists", meta, ch)

    @v_args(meta=True)
    def forall(self, meta: Any, ch: list[Any]) -> S.Quant:
        return self._quant("forall", meta, ch)

    def varlist(self, ch: list[Any]) -> tuple[S.VarDecl, ...]:
        out = []
        for c in ch:
            if isinstance(c, Token) and c.type == "STRAY_COMMA":
                self.diagnostics.append(
                    warning(
                        "W101",
                        "stray ',' after the quantified variables",
                        token_span(self.path, c),
                        hint="remove the comma: write  exists y, z (...)",
                    )
                )
            else:
                out.append(c)
        return tuple(out)

    @v_args(meta=True)
    def vardecl(self, meta: Any, ch: list[Any]) -> S.VarDecl:
        return S.VarDecl(str(ch[0]), str(ch[1]) if len(ch) > 1 else None, span=self._s(meta))

    @v_args(meta=True)
    def compare(self, meta: Any, ch: list[Any]) -> Any:
        span = self._s(meta)
        pairs = []
        for i in range(0, len(ch) - 2, 2):
            left, op, right = ch[i], cmp_op(str(ch[i + 1])), ch[i + 2]
            sp = join_spans(left.span, right.span) if len(ch) > 3 else span
            pairs.append(S.Compare(op, left, right, span=sp))
        return pairs[0] if len(pairs) == 1 else S.And(tuple(pairs), span=span)

    @v_args(meta=True)
    def binop(self, meta: Any, ch: list[Any]) -> S.BinOp:
        # a flat chain  t0 op1 t1 op2 t2 ...  associates to the left
        node = ch[0]
        for i in range(1, len(ch), 2):
            op = "-" if is_minus(ch[i]) else str(ch[i])
            right = ch[i + 1]
            span = join_spans(node.span, right.span) if i + 2 < len(ch) else self._s(meta)
            node = S.BinOp(op, node, right, span=span)
        return node

    @v_args(meta=True)
    def neg(self, meta: Any, ch: list[Any]) -> Any:
        arg = ch[1]
        if isinstance(arg, S.Num) and not arg.text.startswith("-"):
            return S.Num(-arg.value, "-" + arg.text, span=self._s(meta))
        return S.Neg(arg, span=self._s(meta))

    @v_args(meta=True)
    def number(self, meta: Any, ch: list[Any]) -> S.Num:
        return S.Num(read_number(str(ch[0])), str(ch[0]), span=self._s(meta))

    @v_args(meta=True)
    def name(self, meta: Any, ch: list[Any]) -> S.Name:
        return S.Name(str(ch[0]), span=self._s(meta))

    @v_args(meta=True)
    def app(self, meta: Any, ch: list[Any]) -> S.App:
        args = tuple(c for c in ch[1:] if c is not None)
        return S.App(str(ch[0]), args, span=self._s(meta), name_span=token_span(self.path, ch[0]))

    @v_args(meta=True)
    def app_is(self, meta: Any, ch: list[Any]) -> S.Compare:
        span = self._s(meta)
        inner = S.App(str(ch[0]), (ch[1],), span=span, name_span=token_span(self.path, ch[0]))
        return S.Compare("=", inner, ch[2], span=span)

    @v_args(meta=True)
    def true(self, meta: Any, ch: list[Any]) -> S.Bool:
        return S.Bool(True, span=self._s(meta))

    @v_args(meta=True)
    def false(self, meta: Any, ch: list[Any]) -> S.Bool:
        return S.Bool(False, span=self._s(meta))

    def int_lit(self, ch: list[Any]) -> int | Rational:
        value = read_number(str(ch[-1]))
        return -value if len(ch) > 1 else value
