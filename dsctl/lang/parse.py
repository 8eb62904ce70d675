"""Text to syntax trees: the lark grammars in ``dsctl/lang/grammars/``, a positional transformer, and syntax errors
turned into diagnostics that say what was expected."""

from __future__ import annotations

import difflib
import json
import re
import sys
from collections.abc import Callable
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ..diagnostics import SOURCES, Diagnostic, DsctlError, InputError, error, warning
from . import syntax as S
from .parsercache import cached_parser

# Each language is its own grammar file over the shared lexical syntax and expressions.
GRAMMAR_FILES = {
    "bat": ("common", "bat"),
    "golog": ("common", "program", "golog"),
    "map": ("common", "program", "map"),
    "trace": ("common", "trace"),
}
START = {"bat": "bat_file", "golog": "golog_file", "map": "map_file", "trace": "trace_file"}
KIND_OF_SUFFIX = {".bat": "bat", ".golog": "golog", ".map": "map", ".trace": "trace"}


def grammar_dir() -> Path:
    """The grammars, shipped inside the package beside this module."""
    d = Path(__file__).resolve().parent / "grammars"
    if not (d / "common.lark").is_file():
        raise InputError(error("E001", f"dsctl's grammars are missing (looked in {d})"))
    return d


@cache
def _parser(kind: str) -> Lark:
    d = grammar_dir()
    text = "\n".join((d / f"{n}.lark").read_text(encoding="utf-8") for n in GRAMMAR_FILES[kind])
    options: dict[str, Any] = {
        "parser": "lalr",
        "start": START[kind],
        "propagate_positions": True,
        "maybe_placeholders": True,
    }
    # Never lark's cache=True: it unpickles a file from the shared temporary folder (see parsercache).
    return cached_parser(kind, text, options, lambda: Lark(text, **options))


# ---------------------------------------------------------------- positions


def _span_of(path: str, meta: Any) -> S.Span | None:
    if getattr(meta, "empty", True):
        return None
    return S.Span(path, meta.line, meta.column, meta.end_line, meta.end_column, meta.start_pos, meta.end_pos)


def _tok_span(path: str, tok: Token) -> S.Span:
    return S.Span(
        path,
        tok.line or 1,
        tok.column or 1,
        tok.end_line or tok.line or 1,
        tok.end_column or (tok.column or 1) + len(tok),
        tok.start_pos or 0,
        tok.end_pos or 0,
    )


def _number(text: str) -> int | Fraction:
    return Fraction(text) if "." in text else int(text)


def _minus(tok: Any) -> bool:
    return isinstance(tok, Token) and tok.type == "MINUS"


# ---------------------------------------------------------------- the transformer


class _Builder(Transformer):  # type: ignore[misc]
    """Builds syntax nodes bottom-up; ``diagnostics`` collects the warnings that parsing can see."""

    def __init__(self, path: str):
        super().__init__()
        self.path = path
        self.diagnostics: list[Diagnostic] = []

    def _s(self, meta: Any) -> S.Span | None:
        return _span_of(self.path, meta)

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
        return S.Or(_flatten(S.Or, ch[0::2]), span=self._s(meta))

    @v_args(meta=True)
    def conj(self, meta: Any, ch: list[Any]) -> S.And:
        return S.And(_flatten(S.And, ch[0::2]), span=self._s(meta))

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
                        _tok_span(self.path, c),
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
            left, op, right = ch[i], _cmp_op(str(ch[i + 1])), ch[i + 2]
            sp = _join(left.span, right.span) if len(ch) > 3 else span
            pairs.append(S.Compare(op, left, right, span=sp))
        return pairs[0] if len(pairs) == 1 else S.And(tuple(pairs), span=span)

    @v_args(meta=True)
    def binop(self, meta: Any, ch: list[Any]) -> S.BinOp:
        # a flat chain  t0 op1 t1 op2 t2 ...  associates to the left
        node = ch[0]
        for i in range(1, len(ch), 2):
            op = "-" if _minus(ch[i]) else str(ch[i])
            right = ch[i + 1]
            span = _join(node.span, right.span) if i + 2 < len(ch) else self._s(meta)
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
        return S.Num(_number(str(ch[0])), str(ch[0]), span=self._s(meta))

    @v_args(meta=True)
    def name(self, meta: Any, ch: list[Any]) -> S.Name:
        return S.Name(str(ch[0]), span=self._s(meta))

    @v_args(meta=True)
    def app(self, meta: Any, ch: list[Any]) -> S.App:
        args = tuple(c for c in ch[1:] if c is not None)
        return S.App(str(ch[0]), args, span=self._s(meta), name_span=_tok_span(self.path, ch[0]))

    @v_args(meta=True)
    def app_is(self, meta: Any, ch: list[Any]) -> S.Compare:
        span = self._s(meta)
        inner = S.App(str(ch[0]), (ch[1],), span=span, name_span=_tok_span(self.path, ch[0]))
        return S.Compare("=", inner, ch[2], span=span)

    @v_args(meta=True)
    def true(self, meta: Any, ch: list[Any]) -> S.Bool:
        return S.Bool(True, span=self._s(meta))

    @v_args(meta=True)
    def false(self, meta: Any, ch: list[Any]) -> S.Bool:
        return S.Bool(False, span=self._s(meta))

    def int_lit(self, ch: list[Any]) -> int | Fraction:
        value = _number(str(ch[-1]))
        return -value if len(ch) > 1 else value

    # -- programs
    @v_args(meta=True)
    def choice(self, meta: Any, ch: list[Any]) -> S.Choice:
        return S.Choice(_flatten(S.Choice, ch[0::2]), span=self._s(meta))

    @v_args(meta=True)
    def seq(self, meta: Any, ch: list[Any]) -> Any:
        if len(ch) == 1:
            return ch[0]
        return S.Seq(_flatten(S.Seq, ch), span=self._s(meta))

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
        return S.Call(str(ch[0]), args, span=self._s(meta), name_span=_tok_span(self.path, ch[0]))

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


def _flatten(kind: type, items: list[Any]) -> tuple[Any, ...]:
    out: list[Any] = []
    for c in items:
        out.extend(c.parts if isinstance(c, kind) else [c])  # type: ignore[attr-defined]
    return tuple(out)


def _join(a: S.Span | None, b: S.Span | None) -> S.Span | None:
    if a is None or b is None:
        return a or b
    return S.Span(a.path, a.line, a.column, b.end_line, b.end_column, a.start, b.end)


_CMP = {"≠": "!=", "≤": "<=", "≥": ">="}


def _cmp_op(op: str) -> str:
    return _CMP.get(op, op)


# ---------------------------------------------------------------- syntax errors


_PRETTY = {
    "NAME": "a name",
    "NUMBER": "a number",
    "STRING": 'a quoted file name ("x.bat")',
    "CMP": "a comparison (= != < <= > >=)",
    "IFF": "'<->'",
    "IMPLIES": "'->'",
    "AND": "'&'",
    "OR": "'|'",
    "NOT": "'~'",
    "MINUS": "'-'",
    "PLUS": "'+'",
    "MULOP": "'*' or '/'",
    "STAR": "'*'",
    "MAPSTO": "'|->'",
    "NATURE": "'nature'",
    "BOX": "'□'",
    "STRAY_COMMA": "','",
    "_LANGLE": "'⟨'",
    "_RANGLE": "'⟩'",
    "$END": "the end of the file",
    "FORMULA": "a formula or a term",
}

_KEYWORDS = (
    "sort fluent action def rigid initially uniform for in if then elif else fi while do done nil proc end "
    "theory mapping high low pi exists forall nature true false"
).split()


def _describe_terminal(kind: str, name: str) -> str:
    if name in _PRETTY:
        return _PRETTY[name]
    try:
        term = _parser(kind).get_terminal(name)
    except KeyError:
        return name
    pattern = term.pattern
    if pattern.type == "str":
        return f"'{pattern.value}'"
    return name.lower()


_EXPR_START = {"NAME", "NUMBER", "LPAR", "NOT", "MINUS"}


def _expected(kind: str, names: set[str] | frozenset[str] | list[str]) -> list[str]:
    names = set(names)
    if _EXPR_START <= names:
        # where any formula or term may start, say so instead of listing every way one can start
        lark = _parser(kind)
        starters = {
            t.name
            for t in lark.terminals
            if t.pattern.type == "str"
            and t.pattern.value in ("exists", "forall", "∃", "∀", "true", "false", "⊤", "⊥", "if")
        }
        names = (names - _EXPR_START - starters) | {"FORMULA"}
    hidden = {"STRAY_COMMA", "COMMENT"}
    descs = sorted({_describe_terminal(kind, n) for n in names if n not in hidden})
    return descs


def _pos_to_linecol(text: str, pos: int) -> tuple[int, int]:
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return line, col


def _previous_token_end(text: str, pos: int) -> int:
    """Where the last token before ``pos`` ends (skipping blanks, line and block comments)."""
    i = pos
    while i > 0:
        chunk = text[:i]
        stripped = chunk.rstrip()
        if len(stripped) != len(chunk):
            i = len(stripped)
            continue
        if chunk.endswith("*/"):
            start = chunk.rfind("/*")
            if start >= 0:
                i = start
                continue
        line_start = chunk.rfind("\n") + 1
        line = chunk[line_start:]
        m = re.search(r"(//|#).*\Z", line)
        if m and not line[: m.start()].count('"') % 2:
            i = line_start + m.start()
            continue
        return i
    return 0


def _previous_word(text: str, end: int) -> tuple[str, int] | None:
    m = re.search(r"([^\W\d]\w*)\Z", text[:end])
    return (m.group(1), m.start()) if m else None


def syntax_diagnostic(kind: str, path: str, text: str, exc: UnexpectedInput) -> Diagnostic:
    """One clear diagnostic for a syntax error: what was found, what was expected, and where."""
    pos = getattr(exc, "pos_in_stream", None) or 0
    expected: list[str] = []
    found = "this"
    at_end = False
    width = 1
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        names: Any = exc.expected
        ip = getattr(exc, "interactive_parser", None)
        if ip is not None:
            try:  # LALR merges states; simulating each token gives the exact set
                names = ip.accepts() or names
            except Exception:  # pragma: no cover - fall back to the table's set
                pass
        expected = _expected(kind, names)
        if tok.type == "$END":
            at_end = True
            pos = len(text)
        else:
            pos = tok.start_pos if tok.start_pos is not None else pos
            word = _word_at(text, pos)
            found = f"'{word or tok}'"
            width = max(1, len(word or str(tok)))
    elif isinstance(exc, UnexpectedCharacters):
        if pos >= len(text):
            at_end = True
        else:
            found = f"'{text[pos]}'"
            if not _can_start_token(kind, text[pos]):
                found = f"character '{text[pos]}' (U+{ord(text[pos]):04X}), which dsctl's languages do not use"
            else:
                expected = _expected(kind, exc.allowed or set())
    elif isinstance(exc, UnexpectedEOF):
        at_end = True
        pos = len(text)
        expected = _expected(kind, [str(x) for x in exc.expected])
    if at_end:
        found = "end of file"

    prev_end = _previous_token_end(text, pos)
    if at_end:
        pos = prev_end  # point just after the last thing written, not at a line that does not exist
    line, col = _pos_to_linecol(text, pos)
    span = S.Span(path, line, col, line, col + width, pos, pos + width)
    hint = None

    # A missing ';' is best shown right after the statement it should end.
    if "';'" in expected:
        pline, pcol = _pos_to_linecol(text, prev_end)
        if pline < line or at_end:
            span = S.Span(path, pline, pcol, pline, pcol + 1, prev_end, prev_end + 1)
            hint = "add ';' here"
    # A misspelt keyword: the word found is close to a keyword the grammar wanted there, or the word
    # before it, standing where a statement starts, is close to some keyword.
    wanted = [e[1:-1] for e in expected if e[1:-1] in _KEYWORDS]
    close_here: list[str] = []
    if isinstance(exc, UnexpectedToken) and exc.token.type == "NAME":
        close_here = difflib.get_close_matches(str(exc.token), wanted, n=1, cutoff=0.6)
        if close_here:
            hint = f"did you mean '{close_here[0]}'?"
    if not close_here and hint is None:
        before = _previous_word(text, prev_end if not at_end else pos)
        if before is not None and _starts_statement(text, before[1]):
            close = difflib.get_close_matches(before[0], _KEYWORDS, n=1, cutoff=0.75)
            if close and close[0] != before[0]:
                wline, wcol = _pos_to_linecol(text, before[1])
                span = S.Span(path, wline, wcol, wline, wcol + len(before[0]), before[1], before[1] + len(before[0]))
                hint = f"did you mean '{close[0]}'?"
    if not at_end and pos < len(text) and text[pos] in "⊂⇔⇒⇐∈":
        hint = "dsctl writes implication as '->' or '⊃' and equivalence as '<->' or '≡'"

    exp_text = ", ".join(expected[:12]) + (", …" if len(expected) > 12 else "")
    message = f"unexpected {found}"
    if expected:
        message += f"; expected {exp_text}"
    return error("E100", message, span, hint=hint)


def _word_at(text: str, pos: int) -> str | None:
    m = re.match(r"[^\W\d]\w*'*", text[pos:])
    return m.group(0) if m else None


def _starts_statement(text: str, pos: int) -> bool:
    """Whether only blanks, comments or a ';' stand between the line's start (or the last ';') and pos."""
    before = text[:pos]
    cut = max(before.rfind("\n"), before.rfind(";"))
    return before[cut + 1 :].strip() == ""


def _can_start_token(kind: str, ch: str) -> bool:
    """Whether some terminal of the language can begin with ``ch``."""
    lark = _parser(kind)
    for t in lark.terminals:
        pat = t.pattern
        try:
            if pat.type == "str":
                if pat.value.startswith(ch):
                    return True
            elif re.match(pat.to_regexp(), ch + "a0") or re.match(pat.to_regexp(), ch):
                return True
        except re.error:  # pragma: no cover
            return True
    return ch.isspace()


# ---------------------------------------------------------------- entry points


class ParseResult:
    """A parsed file and the warnings or errors found on the way."""

    def __init__(self, tree: S.SourceFile | None, diagnostics: list[Diagnostic]):
        self.tree = tree
        self.diagnostics = diagnostics

    @property
    def ok(self) -> bool:
        return self.tree is not None and not any(d.is_error for d in self.diagnostics)


def kind_of(path: str | Path) -> str | None:
    return KIND_OF_SUFFIX.get(Path(path).suffix)


def parse_text(text: str, kind: str, path: str = "<input>") -> ParseResult:
    """Parse ``text`` as ``kind`` (bat, golog, map or trace); never raises on bad input."""
    SOURCES.add(path, text)
    if kind == "trace" and text.lstrip().startswith("["):
        return _parse_json_trace(text, path)
    if kind == "trace":
        fast = _fast_trace(text, path)
        if fast is not None:
            return ParseResult(fast, [])
    builder = _Builder(path)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 20_000))
    try:
        tree = _parser(kind).parse(text)
        node = builder.transform(tree)
    except UnexpectedInput as exc:
        first = syntax_diagnostic(kind, path, text, exc)
        return ParseResult(None, [first] + (_more_syntax_errors(text, path, first) if kind == "bat" else []))
    except (RecursionError, VisitError) as exc:
        if isinstance(exc, VisitError) and not isinstance(exc.orig_exc, RecursionError):
            raise exc.orig_exc from exc  # pragma: no cover - a bug in the transformer
        return ParseResult(
            None,
            [
                error(
                    "E106",
                    "the file nests too deeply for dsctl to read",
                    S.Span(path, 1, 1, 1, 2),
                    hint="split deeply nested formulas or programs into definitions or procedures",
                )
            ],
        )
    finally:
        sys.setrecursionlimit(old)
    result = _wrap(kind, path, node)
    return ParseResult(result, builder.diagnostics)


def _statements(text: str) -> list[tuple[int, int]]:
    """The top-level statements of a theory: spans ending in a ';' outside brackets, strings and
    comments."""
    out: list[tuple[int, int]] = []
    depth = 0
    start = 0
    i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i) or c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
            continue
        if c == '"':
            j = text.find('"', i + 1)
            i = n if j < 0 else j + 1
            continue
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth = max(0, depth - 1)
        elif c == ";" and depth == 0:
            out.append((start, i + 1))
            start = i + 1
        i += 1
    if text[start:].strip():
        out.append((start, n))
    return out


def _more_syntax_errors(text: str, path: str, first: Diagnostic, limit: int = 20) -> list[Diagnostic]:
    """After the first syntax error of a theory, parse its other statements one by one (each in
    place, so that positions stay right) and report their syntax errors too."""
    assert first.span is not None
    out: list[Diagnostic] = []
    for start, end in _statements(text):
        if end <= first.span.start or start <= first.span.start < end:
            continue  # before the first error, or the statement that holds it
        chunk = "".join(ch if ch == "\n" else " " for ch in text[:start]) + text[start:end]
        try:
            _parser("bat").parse(chunk)
        except UnexpectedInput as exc:
            out.append(syntax_diagnostic("bat", path, chunk, exc))
            if len(out) >= limit:
                break
        except Exception:  # pragma: no cover - deep nesting and the like: the first error stands
            break
    return out


_TRACE_SKIP = re.compile(r"(?:\s+|//[^\n]*|#[^\n]*|/\*.*?\*/)*", re.S)
_TRACE_ACTION = re.compile(r"([^\W\d]\w*'*)\s*(?:\(([^()]*)\))?")
_TRACE_VALUE = re.compile(r"\s*(?:([-−]?\s*(?:\d+(?:\.\d+)?|\.\d+))|([^\W\d]\w*'*))\s*\Z")


def _fast_trace(text: str, path: str) -> S.TraceFile | None:
    """Traces of thousands of actions, read without the general parser: the same language (the
    grammar in grammars/trace.lark), or None to let the parser read it and report what is wrong."""
    pos = _TRACE_SKIP.match(text, 0).end()  # type: ignore[union-attr]
    m = re.compile(r"[^\W\d]\w*'*\s*=(?!=)").match(text, pos)
    if m:
        pos = _TRACE_SKIP.match(text, m.end()).end()  # type: ignore[union-attr]
    if pos < len(text) and text[pos] in "<⟨〈":
        pos = _TRACE_SKIP.match(text, pos + 1).end()  # type: ignore[union-attr]
    actions: list[S.TraceAction] = []
    line_starts = [0] + [i + 1 for i, c in enumerate(text) if c == "\n"]

    def where(i: int) -> tuple[int, int]:
        import bisect

        k = bisect.bisect_right(line_starts, i) - 1
        return k + 1, i - line_starts[k] + 1

    while pos < len(text):
        if text[pos] in ">⟩〉":
            pos = _TRACE_SKIP.match(text, pos + 1).end()  # type: ignore[union-attr]
            return S.TraceFile(path, tuple(actions)) if pos == len(text) else None
        m = _TRACE_ACTION.match(text, pos)
        if not m:
            return None
        args: list[int | Fraction | str] = []
        if m.group(2) is not None and m.group(2).strip():
            for part in m.group(2).split(","):
                v = _TRACE_VALUE.match(part)
                if not v:
                    return None
                if v.group(1) is not None:
                    num = v.group(1).replace("−", "-").replace(" ", "")
                    args.append(_number(num.lstrip("-")) * (-1 if num.startswith("-") else 1))
                else:
                    args.append(v.group(2))
        (l1, c1), (l2, c2) = where(m.start()), where(m.end())
        actions.append(S.TraceAction(m.group(1), tuple(args), span=S.Span(path, l1, c1, l2, c2, m.start(), m.end())))
        pos = _TRACE_SKIP.match(text, m.end()).end()  # type: ignore[union-attr]
        if pos < len(text) and text[pos] == ",":
            pos = _TRACE_SKIP.match(text, pos + 1).end()  # type: ignore[union-attr]
    return S.TraceFile(path, tuple(actions))


def _wrap(kind: str, path: str, tree: Any) -> S.SourceFile:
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


def _parse_json_trace(text: str, path: str) -> ParseResult:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        span = S.Span(path, exc.lineno, exc.colno, exc.lineno, exc.colno + 1, exc.pos, exc.pos + 1)
        return ParseResult(None, [error("E105", f"this JSON trace does not parse: {exc.msg}", span)])
    if not isinstance(data, list):
        return ParseResult(None, [error("E105", "a JSON trace must be a list of actions")])
    actions: list[S.TraceAction] = []
    diags: list[Diagnostic] = []
    for i, item in enumerate(data):
        if isinstance(item, str):
            sub = parse_text(item, "trace", f"{path}[{i}]")
            if sub.tree is None or not isinstance(sub.tree, S.TraceFile) or len(sub.tree.actions) != 1:
                diags.append(error("E105", f"entry {i} of the JSON trace is not one action: {item!r}"))
                continue
            actions.append(S.TraceAction(sub.tree.actions[0].name, sub.tree.actions[0].args))
        elif isinstance(item, list) and item and isinstance(item[0], str):
            args: list[Any] = []
            for v in item[1:]:
                if isinstance(v, bool) or not isinstance(v, (int, float, str)):
                    diags.append(error("E105", f"entry {i} of the JSON trace has an argument that is not a value"))
                    break
                args.append(Fraction(str(v)) if isinstance(v, float) else v)
            else:
                actions.append(S.TraceAction(item[0], tuple(args)))
        else:
            diags.append(error("E105", f'entry {i} of the JSON trace is neither "move(-1,0)" nor ["move", -1, 0]'))
    if diags:
        return ParseResult(None, diags)
    return ParseResult(S.TraceFile(path, tuple(actions)), [])


def read_source(path: str | Path) -> str:
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(error("E002", f"no such file: {p}")) from None
    except IsADirectoryError:
        raise InputError(error("E002", f"{p} is a folder, not a file")) from None
    except UnicodeDecodeError as exc:
        raise InputError(error("E002", f"{p} is not UTF-8 text ({exc.reason} at byte {exc.start})")) from None
    except OSError as exc:
        raise InputError(error("E002", f"cannot read {p}: {exc.strerror}")) from None


def parse_file(path: str | Path, kind: str | None = None) -> ParseResult:
    """Read and parse a file; its kind comes from its suffix unless given."""
    kind = kind or kind_of(path)
    if kind is None:
        raise InputError(
            error("E003", f"{path}: unknown kind of file", hint="dsctl reads .bat, .golog, .map and .trace files")
        )
    return parse_text(read_source(path), kind, str(path))


def parse_or_raise(path: str | Path, kind: str | None = None) -> S.SourceFile:
    res = parse_file(path, kind)
    if not res.ok:
        raise DsctlError(res.diagnostics)
    assert res.tree is not None
    return res.tree


ParseFn = Callable[[str, str, str], ParseResult]
