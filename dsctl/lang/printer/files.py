"""Whole files back to text: theories (declarations first, then axioms), programs, mappings, traces."""

from __future__ import annotations

from collections.abc import Iterable
from typing import assert_never

from ...numbers import Rational
from .. import syntax as S
from .expr import INDENT, LEVEL_IFF, WIDTH, decimal_text, format_expr, iff_broken, sub_expr, var_list
from .program import format_program


def _sort_value(v: str | int | Rational) -> str:
    return v if isinstance(v, str) else decimal_text(v)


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
        text = f"{sub_expr(weight, LEVEL_IFF)}: {text}"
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
        return iff_broken(f"□[{item.action_var}] ", item.head, item.body) + ";"
    if isinstance(item, S.PreconditionAxiom):
        return iff_broken("□", S.App("Poss", (S.Name(item.action_var),)), item.body) + ";"
    if isinstance(item, S.LikelihoodAxiom):
        head = S.App("l", (S.Name(item.action_var), S.Name(item.value_var)))
        return iff_broken("□", head, item.body) + ";"
    if isinstance(item, S.OIAxiom):
        head = S.App("oi", (S.Name(item.action_var), S.Name(item.other_var)))
        return iff_broken("□", head, item.body) + ";"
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
        return f"{name}({var_list(params)})"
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


def _trace_value(v: int | Rational | str) -> str:
    return v if isinstance(v, str) else decimal_text(v)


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
