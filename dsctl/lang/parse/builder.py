"""Lark trees to syntax nodes: programs, theories, directives, procedures, mappings and traces, on
top of the expressions of :mod:`dsctl.lang.parse.build_expr`; and the file node of each language."""

from __future__ import annotations

from typing import Any

from lark import Token, v_args

from ...diagnostics import error
from .. import syntax as S
from .build_expr import ExprBuilder, flatten, read_number, token_span

__all__ = ["Builder", "read_number", "wrap_file"]


class Builder(ExprBuilder):
    """Builds syntax nodes bottom-up; ``diagnostics`` collects the warnings that parsing can see."""

    # -- programs
    @v_args(meta=True)
    def choice(self, meta: Any, ch: list[Any]) -> S.Choice:
        return S.Choice(flatten(S.Choice, ch[0::2]), span=self._s(meta))

    @v_args(meta=True)
    def seq(self, meta: Any, ch: list[Any]) -> Any:
        if len(ch) == 1:
            return ch[0]
        return S.Seq(flatten(S.Seq, ch), span=self._s(meta))

    @v_args(meta=True)
    def star(self, meta: Any, ch: list[Any]) -> S.Star:
        return S.Star(ch[0], span=self._s(meta))

    @v_args(meta=True)
    def nil(self, meta: Any, ch: list[Any]) -> S.Nil:
        return S.Nil(span=self._s(meta))

    @v_args(meta=True)
    def test(self, meta: Any, ch: list[Any]) -> S.Test:
        return S.Test(ch[0], span=self._s(meta))

    @v_args(meta=True)
    def call(self, meta: Any, ch: list[Any]) -> S.Call:
        args = tuple(c for c in ch[1:] if c is not None)
        return S.Call(str(ch[0]), args, span=self._s(meta), name_span=token_span(self.path, ch[0]))

    @v_args(meta=True)
    def if_prog(self, meta: Any, ch: list[Any]) -> S.If:
        branches = [(ch[0], ch[1])] + [c for c in ch[2:-1]]
        return S.If(tuple(branches), ch[-1], span=self._s(meta))

    def elif_prog(self, ch: list[Any]) -> tuple[Any, Any]:
        return (ch[0], ch[1])

    @v_args(meta=True)
    def while_prog(self, meta: Any, ch: list[Any]) -> S.While:
        return S.While(ch[0], ch[1], span=self._s(meta))

    @v_args(meta=True)
    def pi_prog(self, meta: Any, ch: list[Any]) -> S.Pi:
        return S.Pi(ch[0], ch[1], span=self._s(meta))

    # -- theories
    @v_args(meta=True)
    def sort_decl(self, meta: Any, ch: list[Any]) -> S.SortDecl:
        return S.SortDecl(str(ch[0]), ch[1], span=self._s(meta))

    @v_args(meta=True)
    def range(self, meta: Any, ch: list[Any]) -> S.RangeSort:
        lo, hi = ch
        if not isinstance(lo, int) or not isinstance(hi, int):
            self.diagnostics.append(error("E104", "a range's bounds must be whole numbers", self._s(meta)))
            lo, hi = int(lo), int(hi)
        return S.RangeSort(lo, hi, span=self._s(meta))

    @v_args(meta=True)
    def enum(self, meta: Any, ch: list[Any]) -> S.EnumSort:
        return S.EnumSort(tuple(c for c in ch if c is not None), span=self._s(meta))

    def enum_name(self, ch: list[Any]) -> str:
        return str(ch[0])

    @v_args(meta=True)
    def sort_alias(self, meta: Any, ch: list[Any]) -> S.AliasSort:
        return S.AliasSort(str(ch[0]), span=self._s(meta))

    @v_args(meta=True)
    def fluent_decl(self, meta: Any, ch: list[Any]) -> S.FluentDecl:
        params = tuple(c for c in ch[1:] if isinstance(c, S.Param))
        result = ch[-1] if isinstance(ch[-1], Token) and len(ch) > 1 else None
        return S.FluentDecl(str(ch[0]), params, str(result) if result is not None else None, span=self._s(meta))

    @v_args(meta=True)
    def param(self, meta: Any, ch: list[Any]) -> S.Param:
        if len(ch) == 2:
            return S.Param(str(ch[1]), str(ch[0]), span=self._s(meta))
        return S.Param(str(ch[0]), span=self._s(meta))

    @v_args(meta=True)
    def action_decl(self, meta: Any, ch: list[Any]) -> S.ActionDecl:
        params = tuple(c for c in ch[1:] if isinstance(c, S.Param))
        return S.ActionDecl(str(ch[0]), params, span=self._s(meta))

    @v_args(meta=True)
    def aparam(self, meta: Any, ch: list[Any]) -> S.Param:
        nature = isinstance(ch[0], Token) and ch[0].type == "NATURE"
        rest = [str(c) for c in ch[1:]] if nature else [str(c) for c in ch]
        if len(rest) == 2:
            return S.Param(rest[1], rest[0], nature, span=self._s(meta))
        return S.Param(rest[0], None, nature, span=self._s(meta))

    @v_args(meta=True)
    def def_decl(self, meta: Any, ch: list[Any]) -> S.DefDecl:
        params = tuple(str(c) for c in ch[1:-1] if c is not None)
        return S.DefDecl(str(ch[0]), params, ch[-1], span=self._s(meta))

    @v_args(meta=True)
    def ssa(self, meta: Any, ch: list[Any]) -> Any:
        ch = [c for c in ch if not (isinstance(c, Token) and c.type == "BOX")]
        var, expr = str(ch[0]), ch[1]
        span = self._s(meta)
        if isinstance(expr, S.Iff):
            return S.SuccessorStateAxiom(var, expr.left, expr.right, span=span)
        self.diagnostics.append(
            error(
                "E110",
                "a successor state axiom must have the form  [a] F(x) <-> formula",
                span,
                hint="write the effect condition on the right of '<->'",
            )
        )
        return S.BadAxiom(expr, span=span)

    @v_args(meta=True)
    def axiom(self, meta: Any, ch: list[Any]) -> Any:
        ch = [c for c in ch if not (isinstance(c, Token) and c.type == "BOX")]
        expr = ch[0]
        span = self._s(meta)
        if isinstance(expr, S.Iff) and isinstance(expr.left, S.App):
            head = expr.left
            vars_ = [a.id if isinstance(a, S.Name) else None for a in head.args]
            if head.name == "Poss" and len(vars_) == 1 and vars_[0]:
                return S.PreconditionAxiom(vars_[0], expr.right, span=span)
            if head.name == "l" and len(vars_) == 2 and all(vars_):
                return S.LikelihoodAxiom(vars_[0], vars_[1], expr.right, span=span)  # type: ignore[arg-type]
            if head.name == "oi" and len(vars_) == 2 and all(vars_):
                return S.OIAxiom(vars_[0], vars_[1], expr.right, span=span)  # type: ignore[arg-type]
        if (
            isinstance(expr, S.Compare)
            and expr.op == "="
            and isinstance(expr.left, S.App)
            and expr.left.name == "l"
            and len(expr.left.args) == 1
            and isinstance(expr.left.args[0], S.App)
        ):
            return S.LikelihoodEquation(expr.left.args[0], expr.right, span=span)
        self.diagnostics.append(
            error(
                "E111",
                "this statement is not an axiom dsctl knows",
                span,
                notes=(
                    "axioms are  [a] F(x) <-> ...,  Poss(a) <-> ...,  l(a, u) <-> ...,  l(A(x)) = term,"
                    "  oi(a, a') <-> ...",
                ),
            )
        )
        return S.BadAxiom(expr, span=span)

    @v_args(meta=True)
    def initially(self, meta: Any, ch: list[Any]) -> S.Initially:
        kind, alts = ch[0]
        return S.Initially(kind, alts, span=self._s(meta))

    @v_args(meta=True)
    def init_known(self, meta: Any, ch: list[Any]) -> tuple[str, tuple[S.Alternative, ...]]:
        return ("known", (S.Alternative(ch[0], span=self._s(meta)),))

    def init_uniform(self, ch: list[Any]) -> tuple[str, tuple[S.Alternative, ...]]:
        return ("uniform", tuple(ch))

    def init_weighted(self, ch: list[Any]) -> tuple[str, tuple[S.Alternative, ...]]:
        return ("weighted", tuple(ch))

    @v_args(meta=True)
    def init_alt(self, meta: Any, ch: list[Any]) -> S.Alternative:
        return S.Alternative(ch[0], None, tuple(ch[1:]), span=self._s(meta))

    @v_args(meta=True)
    def init_walt(self, meta: Any, ch: list[Any]) -> S.Alternative:
        return S.Alternative(ch[1], ch[0], tuple(ch[2:]), span=self._s(meta))

    @v_args(meta=True)
    def generator(self, meta: Any, ch: list[Any]) -> S.Generator:
        return S.Generator(str(ch[0]), ch[1], span=self._s(meta))

    # -- directives, procedures, mappings, traces
    @v_args(meta=True)
    def theory_dir(self, meta: Any, ch: list[Any]) -> S.Directive:
        return S.Directive("theory", str(ch[0])[1:-1], span=self._s(meta))

    @v_args(meta=True)
    def mapping_dir(self, meta: Any, ch: list[Any]) -> S.Directive:
        return S.Directive("mapping", str(ch[0])[1:-1], span=self._s(meta))

    @v_args(meta=True)
    def high_dir(self, meta: Any, ch: list[Any]) -> S.Directive:
        return S.Directive("high", str(ch[0])[1:-1], span=self._s(meta))

    @v_args(meta=True)
    def low_dir(self, meta: Any, ch: list[Any]) -> S.Directive:
        return S.Directive("low", str(ch[0])[1:-1], span=self._s(meta))

    @v_args(meta=True)
    def proc_decl(self, meta: Any, ch: list[Any]) -> S.ProcDecl:
        params = tuple(c for c in ch[1:-1] if isinstance(c, S.VarDecl))
        return S.ProcDecl(str(ch[0]), params, ch[-1], span=self._s(meta))

    @v_args(meta=True)
    def fluent_map(self, meta: Any, ch: list[Any]) -> S.FluentMapping:
        params = tuple(c for c in ch[1:-1] if isinstance(c, S.VarDecl))
        return S.FluentMapping(str(ch[0]), params, ch[-1], span=self._s(meta))

    @v_args(meta=True)
    def action_map(self, meta: Any, ch: list[Any]) -> S.ActionMapping:
        params = tuple(c for c in ch[1:-1] if isinstance(c, S.VarDecl))
        return S.ActionMapping(str(ch[0]), params, ch[-1], span=self._s(meta))

    @v_args(meta=True)
    def gaction(self, meta: Any, ch: list[Any]) -> S.TraceAction:
        return S.TraceAction(str(ch[0]), tuple(c for c in ch[1:] if c is not None), span=self._s(meta))


def wrap_file(kind: str, path: str, tree: Any) -> S.SourceFile:
    items = list(tree.children)
    if kind == "bat":
        return S.TheoryFile(path, tuple(items))
    if kind == "golog":
        # And, Or, Seq and Choice are flattened: grouping does not change their meaning.
        main = items[-1] if items and not isinstance(items[-1], (S.Directive, S.ProcDecl)) else None
        body = items[:-1] if main is not None else items
        return S.ProgramFile(
            path,
            tuple(i for i in body if isinstance(i, S.Directive)),
            tuple(i for i in body if isinstance(i, S.ProcDecl)),
            main,
        )
    if kind == "map":
        return S.MappingFile(
            path,
            tuple(i for i in items if isinstance(i, S.Directive)),
            tuple(i for i in items if isinstance(i, S.FluentMapping)),
            tuple(i for i in items if isinstance(i, S.ActionMapping)),
        )
    actions = tuple(i for i in items if isinstance(i, S.TraceAction))
    return S.TraceFile(path, actions)
