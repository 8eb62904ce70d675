// Σ_goto: the high-level theory of the paper (Section 3), corrected. No noise, no sensing: the
// robot goes to near or far in one action. See README.md for what differs from the printed axioms
// (goto-as-printed.bat) and why.

sort Place = {near, far};

fluent At(Place);

action goto(l: Place);

// After a, the robot is at l if a is goto(l), or if a is no goto and it was at l.
□[a] At(l) ≡ a = goto(l) ∨ ¬∃x (a = goto(x)) ∧ At(l);

// The robot may go to either place.
□Poss(a) ≡ a = goto(near) ∨ a = goto(far);

// goto is not noisy.
□l(a, u) ≡ ∃x (a = goto(x)) ∧ u = 1.0 ∨ ¬∃x (a = goto(x)) ∧ u = 0.0;

// The agent can tell all actions apart.
□oi(a, a') ≡ a = a';

// Initially the robot is at neither place: it is 3 metres from the wall, which the mapping reads
// as neither near (at most 2) nor far (more than 5). The paper says it is near.
initially ∀l ¬At(l);
