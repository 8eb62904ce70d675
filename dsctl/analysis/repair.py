"""``verify-mapping --repair``: a mapping repaired from its witnesses (issue 22, item 1).

The mapping is verified; the violations name the high-level actions whose refinements are wrong (and
the fluents whose atoms are not isomorphic). Small edits of those refinements (and, only when fluent
edits are allowed, of those fluents' formulas) are generated as syntax-tree rewrites
(:mod:`dsctl.lang.rewrite`), ordered by their size (edited nodes), then by a fixed order of edit
families that the violation kinds suggest, then by the tree's order. Each candidate is printed,
parsed and checked again against the same two theories (which are never edited, nor written), and
verified at the same θ; the first sound and complete candidate is the repair: none smaller exists
among the edits generated. Without one, the candidate that leaves the fewest of the original
violations (and adds none) is shown as a partial repair, with what remains.

Candidates are verified in memory: nothing is written but the output the command is asked for. The
search is deterministic (the same repair every run) as long as it finishes within its time budget.
"""

from __future__ import annotations

import difflib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from .. import core as C
from ..diagnostics import DsctlError
from ..lang import rewrite as R
from ..lang import syntax as S
from ..lang.check import check_mapping
from ..lang.loader import Loader
from ..lang.parse import parse_text
from ..lang.printer import format_file
from ..numbers import ONE, rational
from ..sources import SourceMap
from .verify import Stuck, Verification, Verifier, Violation, verify_mapping
from .verify.results import Num

# edit families tried first for each kind of violation (at equal size): a kind's own remedy first
_FAMILY_ORDER: dict[str, tuple[str, ...]] = {
    "stuck": ("insert", "replace", "condition", "guard", "delete", "fluent"),
    "non-termination": ("insert", "replace", "condition", "delete", "guard", "fluent"),
    "precondition": ("guard", "condition", "insert", "replace", "delete", "fluent"),
    "effect": ("condition", "fluent", "insert", "replace", "guard", "delete"),
    "isomorphism": ("condition", "fluent", "insert", "replace", "guard", "delete"),
    "initial state": ("fluent", "condition", "insert", "replace", "delete", "guard"),
}
_FAMILIES = ("insert", "replace", "condition", "guard", "delete", "fluent")

# a violation's kind, its high-level action (as printed; "" for the initial pair) and, for "stuck", the
# primitive action it is stuck on
Group = tuple[str, str, str]


class _OutOfTime(Exception):
    pass


class _Lost(Exception):
    """A candidate that can no longer be a repair, nor leave fewer of the original violations."""


@dataclass
class Repair:
    """What the search found: the repair (or the best partial one), its verdict, and the work done."""

    mapping: str
    threshold: Num
    original: Verification
    edits: list[R.Edit] = field(default_factory=list)  # the repair's edits (one candidate: one entry)
    verification: Verification | None = None  # the verdict of the repaired mapping
    before: str = ""  # the mapping as printed (comments are not kept)
    after: str = ""  # the repaired mapping as printed
    tried: int = 0  # candidates generated, printed and read back
    ill_formed: int = 0  # of which the checker rejected (an ill-sorted action, say)
    verified: int = 0  # of which were verified
    generated: int = 0  # candidates in the search (distinct mappings)
    largest: int = 0  # the largest size of a candidate
    out_of_time: bool = False  # --max-seconds ran out before the search did
    max_seconds: float = 0.0
    fluent_edits: bool = False
    targets: list[str] = field(default_factory=list)  # the refinements and fluents edits may touch
    tree: S.MappingFile | None = None  # the repaired mapping's syntax

    @property
    def nothing_to_repair(self) -> bool:
        return self.original.ok

    @property
    def complete(self) -> bool:
        """A sound and complete repair was found (or there was nothing to repair)."""
        return self.original.ok or (self.verification is not None and self.verification.ok)

    @property
    def unproved(self) -> bool:
        """The mapping has no violation within the bounds, but is not proved: nothing was searched."""
        return not self.original.ok and not self.original.violations and not self.original.errors

    @property
    def bounded(self) -> bool:
        """A repair with no violation within the bounds, but not proved (the pairs never repeat)."""
        v = self.verification
        return v is not None and not v.ok and not v.violations and v.sound is None and v.complete is None

    @property
    def size(self) -> int:
        return sum(e.size for e in self.edits)

    def diff(self, name: str) -> str:
        """The unified diff of the mapping's text (both sides as printed) to the repaired one."""
        if not self.edits:
            return ""
        lines = difflib.unified_diff(
            self.before.splitlines(keepends=True),
            self.after.splitlines(keepends=True),
            fromfile=name,
            tofile=f"{name} (repaired)",
        )
        return "".join(lines)

    def remaining(self) -> Verification:
        """The verdict whose violations remain: the partial repair's, or the original's."""
        return self.verification if self.verification is not None else self.original

    def reasons(self) -> list[tuple[str, str]]:
        """The violations that remain, as (kind, high-level action) groups, to say why for each."""
        if self.complete:
            return []
        seen: list[tuple[str, str]] = []
        for v in self.remaining().violations:
            g = _group(v)[:2]
            if g not in seen:
                seen.append(g)
        return seen


def groups(v: Verification) -> set[Group]:
    return {_group(x) for x in v.violations}


def _group(x: Violation) -> Group:
    """A violation's kind and high-level action; for a refinement that gets stuck, also the action it
    is stuck on (an edit that makes it stuck elsewhere has not repaired it)."""
    stuck_on = x.reason.attempt.pretty() if isinstance(x.reason, Stuck) and x.reason.attempt is not None else ""
    return (x.kind, x.hl_action.pretty() if x.hl_action is not None else "", stuck_on)


def repair_mapping(
    path: str | Path,
    *,
    threshold: Num = ONE,
    fluent_edits: bool = False,
    max_seconds: float = 120.0,
    free_vars: str = "forall",
    sources: SourceMap | None = None,
    exact: bool = False,
    epsilon: float | None = None,
    progress: Callable[[int], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
    loader: Loader | None = None,
    bounds: dict[str, int | None] | None = None,
) -> Repair:
    """Search the smallest edit of the mapping at ``path`` that verifies sound and complete at
    ``threshold`` (the mapping and each candidate verified with ``exact``, ``epsilon`` and
    ``bounds``, as verify_mapping's); raises :class:`DsctlError` when the mapping has errors."""
    began = clock()
    loader = loader if loader is not None else Loader(free_vars=free_vars, sources=sources)
    m = loader.mapping(path)
    loaded = loader.load(path, "map")
    tree = loaded.syntax
    assert isinstance(tree, S.MappingFile)  # what a .map file that checked parses to
    kw: dict[str, object] = {"exact": exact, "threshold": threshold}
    if epsilon is not None:
        kw["epsilon"] = epsilon
    # verify_mapping's bounds (max_pairs, max_depth, max_states, max_total_states), as given
    kw.update({k: b for k, b in (bounds or {}).items() if b is not None})
    original = verify_mapping(m, **kw)  # type: ignore[arg-type]
    out = Repair(str(path), threshold, original, before=format_file(tree), max_seconds=max_seconds)
    out.fluent_edits = fluent_edits
    if original.ok or original.errors or not original.violations:
        return out  # nothing to repair (or, within a bound, nothing found to repair)
    if not fluent_edits and any(x.kind == "initial state" for x in original.violations):
        return out  # the initial pair is the theories' and the fluent mapping's: no refinement edit helps
    actions, fluents = _targets(original, fluent_edits)
    out.targets = [f"m({a})" for a in sorted(actions)] + [f"fluent {f}" for f in sorted(fluents)]
    low = [(a.name, [_small(p.sort) for p in a.agent_params]) for a in m.low.actions.values()]
    numbers = (rational(threshold),) if threshold != 1 else ()  # a belief threshold may be set to θ
    high = loader.load(m.high.path, "bat").syntax
    poss = (
        next((i for i in high.items if isinstance(i, S.PreconditionAxiom)), None)
        if isinstance(high, S.TheoryFile)
        else None
    )
    cands = _candidates(tree, original, actions, fluents, low, numbers, poss, out)
    old = groups(original)
    best: tuple[tuple[int, int, int], R.Edit, Verification] | None = None
    deadline = began + max_seconds

    def tick(_: object) -> None:
        if clock() > deadline:
            raise _OutOfTime

    for order, cand in enumerate(cands):
        if clock() > deadline:
            out.out_of_time = True
            break
        out.tried += 1
        if progress is not None:
            progress(out.tried)
        cm = _reload(cand.tree, m.high, m.low)
        if cm is None:
            out.ill_formed += 1
            continue
        try:
            v = _verify(cm, kw, tick, old)
        except _Lost:
            out.verified += 1
            continue
        except _OutOfTime:
            out.out_of_time = True
            break
        except DsctlError:  # the edited refinement breaks a rule of the semantics: not a repair
            out.ill_formed += 1
            continue
        out.verified += 1
        if v.ok or (not v.violations and not v.errors and v.sound is None and v.complete is None):
            # proved; or no violation within the bounds (beliefs that never repeat, explored up to
            # --epsilon and --max-pairs): the smallest such candidate, said to be bounded, not proved
            _found(out, cand, v)
            return out
        now = groups(v)
        # a partial repair removes violations and adds none, and still reaches as many pairs: fewer
        # violations because fewer pairs are reached is no repair at all
        if v.sound is not None and now < old and not v.errors and v.pairs >= original.pairs:
            key = (len(now), cand.size, order)
            if best is None or key < best[0]:
                best = (key, cand, v)
    if best is not None:
        _found(out, best[1], best[2])
    return out


def _verify(m: C.MappingDef, kw: dict[str, object], tick: Callable[[object], None], old: set[Group]) -> Verification:
    """The candidate's verdict, or :class:`_Lost` as soon as it has a violation the original did not
    have, or all of the original's: it is then neither a repair nor a partial one. Whichever violation
    shows first, the candidate is lost once it is, so the search's answer does not depend on when."""

    def lost(ver: Verifier) -> None:
        now = {_group(x) for x in ver.violations}
        if not now <= old or now == old:
            raise _Lost

    ver = Verifier(m, progress=tick, **kw)  # type: ignore[arg-type]
    ver.on_violation = lost
    return ver.run()


def _found(out: Repair, cand: R.Edit, v: Verification) -> None:
    out.edits = [cand]
    out.verification = v
    out.tree = cand.tree
    out.after = format_file(cand.tree)


def _targets(v: Verification, fluent_edits: bool) -> tuple[set[str], set[str]]:
    """The high-level actions whose refinements the violations point at, and (with fluent edits) the
    fluents whose atoms are not isomorphic somewhere."""
    actions: set[str] = set()
    fluents: set[str] = set()
    for x in v.violations:
        if x.hl_action is not None and x.kind != "initial state":
            actions.add(x.hl_action.name)
        for mm in x.mismatches:
            fluents.add(mm.atom.split("(", 1)[0])
    return actions, fluents if fluent_edits else set()


def _candidates(
    tree: S.MappingFile,
    original: Verification,
    actions: set[str],
    fluents: set[str],
    low: R.LowActions,
    numbers: R.Numbers,
    poss: S.PreconditionAxiom | None,
    out: Repair,
) -> list[R.Edit]:
    """Every candidate once (by its text), by size, then by family (as the violation kinds suggest),
    then in the order generated."""
    kinds = [x.kind for x in original.violations]
    rank: dict[str, int] = {}
    for k in kinds:
        for f in _FAMILY_ORDER[k]:
            rank.setdefault(f, len(rank))
    for f in _FAMILIES:
        rank.setdefault(f, len(rank))

    def all_edits() -> Iterator[R.Edit]:
        yield from R.single_edits(tree, actions, fluents, low, numbers)
        yield from R.guard_edits(tree, actions, poss)
        yield from R.uniform_edits(tree, actions, low)

    seen = {format_file(tree)}
    # a refinement that gets stuck or runs forever: first the edits inside its loops
    looping = any(k in ("stuck", "non-termination") for k in kinds)
    numbered: list[tuple[tuple[int, int, int, int], R.Edit]] = []
    for i, e in enumerate(all_edits()):
        t = format_file(e.tree)
        if t in seen:
            continue
        seen.add(t)
        numbered.append(((e.size, rank[e.family], 0 if e.in_loop or not looping else 1, i), e))
    numbered.sort(key=lambda p: p[0])
    out.generated = len(numbered)
    out.largest = max((e.size for _, e in numbered), default=0)
    return [e for _, e in numbered]


def _small(sort: C.Sort, most: int = 5) -> list[S.Expr]:
    """The values of a sort an inserted action may take as an argument: all of a small sort's."""
    vs = sort.values
    if not 0 < len(vs) <= most:
        return []
    return [S.Num(v, str(v)) if isinstance(v, int) else S.Name(str(v)) for v in vs]


def _reload(tree: S.MappingFile, high: C.TheoryDef, low: C.TheoryDef) -> C.MappingDef | None:
    """The candidate as the printer writes it, parsed and checked again (None if it has errors)."""
    srcs = SourceMap()
    text = format_file(tree)
    res = parse_text(text, "map", tree.path, srcs)
    if res.tree is None or any(d.is_error for d in res.diagnostics):
        return None
    assert isinstance(res.tree, S.MappingFile)
    m, diags = check_mapping(res.tree, high, low, srcs)
    if m is None or any(d.is_error for d in diags):
        return None
    return m


def output_text(r: Repair, out: Path) -> str:
    """The repaired mapping to write to ``out``: its theories named relative to where it goes."""
    import os

    assert r.tree is not None
    base = Path(r.mapping).parent

    def target(d: S.Directive) -> str:
        where = base / d.target
        try:
            return Path(os.path.relpath(where.resolve(), out.resolve().parent)).as_posix()
        except ValueError:  # another drive: name it whole
            return str(where.resolve())

    return format_file(R.with_directives(r.tree, target))


__all__ = ["Repair", "groups", "output_text", "repair_mapping"]
