"""The report of ``dsctl abstract``, phrased once: the terminal prints these lines, and the JSON's
``"summary"`` holds the same sentences beside the data."""

from __future__ import annotations

from ..analysis.abstract import Abstraction, Cell, issue_text, outcome_text, state_text
from ..numbers import to_json
from .jsonout import SCHEMA_VERSION

LISTED = 20  # differences and issues listed on the terminal (--json has all)


def verdict(ab: Abstraction) -> str:
    """One sentence: what the derived theory is, and how it relates to the written one."""
    if ab.check_errors:
        return "the derived theory does not check: a defect of dsctl abstract (the errors follow)"
    if ab.bounds:
        head = "derived within bounds (" + ", ".join(ab.bounds) + "): correct on the pairs explored, not proved for all"
    elif ab.issues:
        head = "derived; some of what the refinements do cannot be said by a deterministic theory (below)"
    else:
        head = "derived exactly: every refinement explored to the end from every pair"
    c = ab.comparison
    if c is None:
        tail = (
            "no written high-level theory to compare with"
            if not ab.written_errors
            else ("the high-level theory does not load on its own (it may hold declarations only): not compared")
        )
    elif c.equivalent:
        tail = f"same reachable behaviour as {c.written_path}"
    else:
        tail = f"differs from {c.written_path} in {len(c.differences)} way(s)"
    return f"{head}; {tail}"


def verification_sentence(ab: Abstraction) -> str | None:
    v = ab.verification
    if v is None:
        return None

    def yn(x: bool | None) -> str:
        return "yes" if x else ("no" if x is False else "no violation (bounded)")

    return f"verify-mapping with the derived theory: sound {yn(v.sound)}, complete {yn(v.complete)}"


def _cell_line(ab: Abstraction, c: Cell) -> str:
    st = state_text(ab.states[c.state])
    if not c.poss:
        why = "no run of its refinement terminates"
        if c.complete is None:
            why += " (in the part explored)"
        return f"  {c.action.pretty()} in {st}: impossible ({why})"
    assert c.effect is not None
    eff = state_text(ab.states[c.effect])
    if c.deterministic and c.complete:
        return f"  {c.action.pretty()} in {st}: → {eff}"
    outs = "; ".join(outcome_text(ab, o) for o in c.outcome_list())
    return f"  {c.action.pretty()} in {st}: → {eff} (written; ends in {outs})"


def report_lines(ab: Abstraction, *, transitions: bool = True) -> list[str]:
    """The report, as plain lines (the terminal's)."""
    th = "Know (θ = 1)" if ab.threshold == 1 else f"θ = {ab.threshold}"
    out = [f"abstract {ab.mapping_path}", verdict(ab)]
    rep = (
        "support abstraction (exact: the refinements' conditions are Know-based)"
        if ab.representation == "support"
        else "beliefs with weights"
    )
    out.append(f"read through the mapping with {th}; {rep}")
    out.append(
        f"explored {ab.pairs} pairs of high-level state and low-level belief, {len(ab.actions)} ground high-level "
        f"actions, {ab.ll_states} low-level states in their refinements; {len(ab.states)} high-level states found"
    )
    out.append(f"initial state  {state_text(ab.states[0])}")
    if transitions:
        out.append("transitions (from the states explored):")
        for c in sorted(ab.cells, key=lambda c: (c.state, ab.actions.index(c.action))):
            out.append(_cell_line(ab, c))
    if ab.issues:
        out.append(f"what a deterministic theory cannot say ({len(ab.issues)}):")
        for i in ab.issues[:LISTED]:
            out.append("  " + issue_text(ab, i))
        if len(ab.issues) > LISTED:
            out.append(f"  and {len(ab.issues) - LISTED} more (--json lists all)")
    cmp = ab.comparison
    if cmp is not None:
        out.append(
            f"compared with {cmp.written_path}: {cmp.written_states} reachable states and {cmp.written_transitions} "
            f"transitions there, {cmp.derived_states} and {cmp.derived_transitions} in the derived theory"
        )
        for d in cmp.differences[:LISTED]:
            where = "{" + ", ".join(d.state) + "}"
            if d.kind == "initial state":
                out.append(f"  initial state: written {d.written}, derived {d.derived}")
            elif d.kind == "transition":
                out.append(f"  {d.action} in {where}: written {d.written}, derived {d.derived}")
            else:
                out.append(f"  state {where}: {d.written} in the written theory, {d.derived} in the derived one")
        if len(cmp.differences) > LISTED:
            out.append(f"  and {len(cmp.differences) - LISTED} more (--json lists all)")
    vs = verification_sentence(ab)
    if vs is not None:
        out.append(vs)
    return out


def abstraction_json(ab: Abstraction) -> dict[str, object]:
    """``dsctl abstract --json`` (docs/cli.md lists the keys)."""
    c = ab.comparison
    v = ab.verification
    return {
        "schema": SCHEMA_VERSION,
        "mapping": ab.mapping_path,
        "high": ab.high_path,
        "threshold": to_json(ab.threshold),
        "representation": ab.representation,
        "verdict": verdict(ab),
        "summary": report_lines(ab, transitions=False),
        "exact": ab.exact,
        "bounded": ab.bounded,
        "bounds": list(ab.bounds),
        "epsilon": ab.epsilon,
        "pairs": ab.pairs,
        "ll_states": ab.ll_states,
        "initial": ab.states[0].atom_list(),
        "states": [
            {"index": s.index, "atoms": s.atom_list(), "undetermined": list(s.undetermined), "explored": s.explored}
            for s in ab.states
        ],
        "transitions": [
            {
                "state": cl.state,
                "action": cl.action.pretty(),
                "possible": cl.poss,
                "terminates_almost_surely": cl.complete,
                "deterministic": cl.deterministic,
                "effect": cl.effect,
                "bounded": cl.bounded,
                "beliefs": cl.beliefs,
                "outcomes": [
                    {"kind": o.kind, "state": o.state, "low": to_json(o.low), "high": to_json(o.high)}
                    for o in cl.outcome_list()
                ],
            }
            for cl in sorted(ab.cells, key=lambda x: (x.state, ab.actions.index(x.action)))
        ],
        "issues": [
            {
                "kind": i.kind,
                "state": i.state,
                "action": i.action.pretty() if i.action is not None else None,
                "atoms": list(i.atoms),
                "message": issue_text(ab, i),
            }
            for i in ab.issues
        ],
        "comparison": None
        if c is None
        else {
            "written": c.written_path,
            "equivalent": c.equivalent,
            "written_states": c.written_states,
            "derived_states": c.derived_states,
            "written_transitions": c.written_transitions,
            "derived_transitions": c.derived_transitions,
            "differences": [
                {"kind": d.kind, "state": list(d.state), "action": d.action, "written": d.written, "derived": d.derived}
                for d in c.differences
            ],
        },
        "verification": None
        if v is None
        else {
            "sound": v.sound,
            "complete": v.complete,
            "bounded": v.bounded,
            "bounds": list(v.bounds),
            "violations": [x.kind for x in v.violations],
        },
        "check_errors": [d.message for d in ab.check_errors],
        "theory": ab.text,
    }
