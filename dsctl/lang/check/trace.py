"""Checking a .trace file: action names, arities and argument sorts against a theory."""

from __future__ import annotations

from ... import core as C
from ...diagnostics import Diagnostic
from .. import syntax as S
from .checker import Checker
from .scope import did_you_mean


def check_trace(
    tree: S.TraceFile, th: C.TheoryDef
) -> tuple[list[tuple[C.ActionSig, tuple[C.Value, ...]]], list[Diagnostic]]:
    """Resolve a trace's actions against a theory: names, arities (nature's arguments included) and sorts."""
    ck = Checker(tree.path)
    out: list[tuple[C.ActionSig, tuple[C.Value, ...]]] = []
    for i, a in enumerate(tree.actions):
        act = th.actions.get(a.name)
        if act is None:
            ck.err("E600", f"step {i}: unknown action '{a.name}'", a.span, hint=did_you_mean(a.name, th.actions))
            continue
        if len(a.args) != len(act.params):
            hint = None
            if len(a.args) == len(act.agent_params) and act.nature_params:
                hint = "a trace gives nature's arguments too: " + act.signature()
            ck.err(
                "E601",
                f"step {i}: {a.name} takes {len(act.params)} argument(s), got {len(a.args)}",
                a.span,
                hint=hint,
                notes=(f"declared as  {act.signature()}",),
            )
            continue
        ok = True
        for j, (v, p) in enumerate(zip(a.args, act.params)):
            if v not in p.sort:
                ck.err(
                    "E602",
                    f"step {i}: {C.format_value(v)} is not a value of {p.sort.describe()} "
                    f"(argument {j + 1} of {a.name})",
                    a.span,
                )
                ok = False
        if ok:
            out.append((act, tuple(a.args)))
    return out, ck.diags
