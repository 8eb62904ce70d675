// Σ_move exactly as printed in the paper (Section 2). The declarations are not printed there;
// they are those of robot.bat. `dsctl check` and `dsctl run` point at the defects; see README.md.

sort Dist = -10..20;
sort Step = -2..2;
sort Reading = -11..21;

fluent Loc(Dist);

action move(x: Step, nature y: Step);
action sonar(nature z: Reading);

def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;

□[a] Loc(x) ≡ ∃y, z, (a = move(y, z) ∧ Loc(l) ∧ x = l + z) ∨ a = sonar(x)
           ∨ ¬∃y, z (a = move(y, z) ∨ a = sonar(y)) ∧ Loc(x);

□Poss(a) ≡ ∃x, y (a = move(x, y) ∧ (x = 1 ∨ x = −1)) ∨ ∃z (a = sonar(z));

□l(a, u) ≡ ∃z (a = sonar(z) ∧ Loc(x) ∧ u = Θ(x, z, .8, .1))
         ∨ ∃x, y (a = move(x, y) ∧ u = Θ(x, y, .6, .2))
         ∨ ¬∃x, y, z (a = move(x, y) ∨ a = sonar(z)) ∧ u = .0;

□oi(a, a') ≡ ∃x, y, z (a = move(x, y) ∧ a' = move(x, z)) ∨ a = a';

initially ∀x (Loc(x) ≡ x = 3);
