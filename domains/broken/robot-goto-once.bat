// Σ_goto with a precondition that forbids going where the robot already is. (Used by
// robot-goto-once.map.)
sort Place = {near, far};
fluent At(Place);
action goto(l: Place);
□[a] At(l) ≡ a = goto(l) ∨ ¬∃x (a = goto(x)) ∧ At(l);
□Poss(a) ≡ ∃x (a = goto(x) ∧ ¬At(x));
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially ∀l ¬At(l);
