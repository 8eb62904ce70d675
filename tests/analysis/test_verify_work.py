"""The work of one refinement step of verify-mapping under a threshold, counted: the probabilities of
the witness runs to the end states of a long chain cost the states of the chain, not the states times
the depth (the gripper's retry loop under θ = 19/20 has beliefs that never settle: runs as long as the
chain), and they are the probabilities the walk back from each state gives (the reference)."""

from __future__ import annotations

from fractions import Fraction as F

from dsctl import api
from dsctl.analysis.verify import error as E
from dsctl.analysis.verify import refinement as R
from dsctl.analysis.verify.pairs import Verifier
from dsctl.semantics.belief import Belief
from tests.conftest import DOMAINS


def reference_path_prob(chain, s, b, worlds) -> float:
    """The probability of the witness run to ``s``, walked back from ``s`` to its start."""
    p = 1.0
    cur = s
    while True:
        prev, _ = chain.parents[cur]
        if prev == 0:
            k = [t for t, _, _ in chain.trans[0][0].outcomes].index(cur)
            return p * float(b.weights[worlds[k]])
        p *= next((float(q) for tr in chain.trans[prev] for t, q, _ in tr.outcomes if t == cur), 1.0)
        cur = prev


def test_witness_probabilities_cost_the_states_of_the_chain(monkeypatch):
    mapping = api.load_mapping(DOMAINS / "gripper" / "pick.map")
    made: list[E.PathProbs] = []

    class Counted(E.PathProbs):
        def __init__(self, *args):
            super().__init__(*args)
            made.append(self)

    chains = []
    explore = R.explore

    def kept(*args, **kwargs):
        chain = explore(*args, **kwargs)
        chains.append(chain)
        return chain

    monkeypatch.setattr(R, "PathProbs", Counted)
    monkeypatch.setattr(R, "explore", kept)
    v = Verifier(mapping, threshold=F(19, 20), exact=True, max_pairs=1, max_states=600, epsilon=None)
    b0 = Belief.initial(v.low, exact=True, support_only=False)
    first = R.Pair(v._hl_initial(), b0, [], {w: R.EMPTY for w in b0.support}, 0, 1.0)
    pick = next(g for g in v.actions if g.name == "pick")
    res = v.refinements.step(first, pick)
    chain, probs = chains[0], made[0]
    assert res.bound == "--max-states 600"
    finals = [s for s, _ in probs.memo.items() if s >= 3]
    assert len(res.successors) > 50  # many end beliefs, at depths up to ~ the states / 3
    assert max(chain.depth) > 150
    # each state's probability is computed once: the work is the states of the chain
    assert len(probs.memo) <= chain.n_states + len(first.b.worlds())
    worlds = first.b.worlds()
    for s in finals:
        ref = reference_path_prob(chain, s, first.b, worlds)
        assert abs(probs.memo[s] - ref) <= 1e-12 * ref


def test_the_states_of_all_refinements_are_bounded_and_the_verdict_says_so():
    """--max-pairs does not bound the states of one refinement step: --max-total-states bounds them all
    (the gripper's first pick alone would explore --max-states), and the verdict is bounded by it."""
    mapping = api.load_mapping(DOMAINS / "gripper" / "pick.map")
    v = Verifier(mapping, threshold=F(19, 20), exact=True, max_pairs=100, max_total_states=700, epsilon=None).run()
    assert v.bounded and v.sound is None and v.complete is None
    assert "--max-total-states 700" in v.bounds and v.bound_reason in v.bounds
    # a step stops once it has the states left, overshooting by at most the outcomes of one expansion
    assert 700 <= v.ll_states <= 700 + 10
    assert v.queued > 0  # what was found and not explored is counted
