// Σ_move: the low-level theory of the paper (Hofmann & Belle, Section 2), corrected.
// A robot drives towards a wall and back. Loc(x): it is x metres from the wall.
// move(x, y): it intends to move x and really moves y (nature's choice, noisy);
// sonar(z): it measures z (nature's choice, noisy). See README.md for what differs from the
// printed axioms (robot-as-printed.bat) and why.

sort Dist = -10..20;        // where the robot can be
sort Step = -2..2;          // how far a move intends to go, and really goes
sort Reading = -11..21;     // what the sonar can read: a distance, off by at most one

fluent Loc(Dist);

action move(x: Step, nature y: Step);
action sonar(nature z: Reading);

// Θ(u, v, c, d): c if u = v, d if they differ by one, 0 otherwise.
def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;

// After a, the robot is at x if a moved it there from l, or if a is not a move and it was at x.
// (The printed axiom also lets sonar(x) put the robot at x, and leaves l free.)
□[a] Loc(x) ≡ ∃y, z (a = move(y, z) ∧ ∃l (Loc(l) ∧ x = l + z))
           ∨ ¬∃y, z (a = move(y, z)) ∧ Loc(x);

// A move goes one step back or forth; sensing is always possible.
□Poss(a) ≡ ∃x, y (a = move(x, y) ∧ (x = 1 ∨ x = -1)) ∨ ∃z (a = sonar(z));

// The sonar reads right with 0.8 and one off with 0.1 each; a move goes as intended with 0.6
// and one off with 0.2 each. (The printed axiom leaves x free in the sonar case.)
□l(a, u) ≡ ∃x, z (a = sonar(z) ∧ Loc(x) ∧ u = Θ(x, z, .8, .1))
         ∨ ∃x, y (a = move(x, y) ∧ u = Θ(x, y, .6, .2))
         ∨ ¬∃x, y, z (a = move(x, y) ∨ a = sonar(z)) ∧ u = .0;

// The robot cannot tell how far it really moved.
□oi(a, a') ≡ ∃x, y, z (a = move(x, y) ∧ a' = move(x, z)) ∨ a = a';

// Initially, the robot is 3 metres away from the wall.
initially ∀x (Loc(x) ≡ x = 3);
