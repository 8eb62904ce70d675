// Σ_goto exactly as printed in the paper (Section 3). The declarations are not printed there;
// they are those of goto.bat. `dsctl verify-mapping goto-as-printed.map` shows the defect.

sort Place = {near, far};

fluent At(Place);

action goto(l: Place);

□[a] At(l) ≡ a = goto(l) ∨ ¬∃x (a = goto(x)) ∧ At(l);

□Poss(a) ≡ a = goto(near) ∨ a = goto(far);

□l(a, u) ≡ ∃x (a = goto(x)) ∧ u = 1.0 ∨ ¬∃x (a = goto(x)) ∧ u = 0.0;

□oi(a, a') ≡ a = a';

initially ∀l (At(l) ≡ l = near);
