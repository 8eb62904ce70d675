// Σ_goto with the initial state the paper prints: the robot starts At(near). (Used by
// robot-initially-near.map.)
sort Place = {near, far};
fluent At(Place);
action goto(l: Place);
□[a] At(l) ≡ a = goto(l) ∨ ¬∃x (a = goto(x)) ∧ At(l);
□Poss(a) ≡ ∃x (a = goto(x));
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially ∀l (At(l) ≡ l = near);
