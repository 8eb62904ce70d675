// Σ_goto whose successor state axiom forgets that going somewhere leaves the other place: after
// goto(l) the robot is At(l) and still wherever it was. (Used by robot-goto-stays.map.)
sort Place = {near, far};
fluent At(Place);
action goto(l: Place);
□[a] At(l) ≡ a = goto(l) ∨ At(l);
□Poss(a) ≡ ∃x (a = goto(x));
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially ∀l ¬At(l);
