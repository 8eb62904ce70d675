// A corridor of 10 cells (0 to 9). Loc(x): the robot is in cell x. It starts in cell 0 and drives
// to the far end; each move is noisy (it goes as intended with 0.6, one cell short or long with 0.2
// each), and so is its range sensor (right with 0.8, one cell off with 0.1 each).

sort Cell = -2..13;          // the corridor and what a noisy move can overshoot by
sort Step = -2..2;           // how far a move intends to go, and really goes
sort Reading = -3..14;       // what the sensor can read: a cell, off by at most one

fluent Loc(Cell);

action move(x: Step, nature y: Step);
action sense(nature z: Reading);

def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;

□[a] Loc(x) ≡ ∃y, z (a = move(y, z) ∧ ∃l (Loc(l) ∧ x = l + z))
           ∨ ¬∃y, z (a = move(y, z)) ∧ Loc(x);

□Poss(a) ≡ ∃x, y (a = move(x, y) ∧ x = 1) ∨ ∃z (a = sense(z));

□l(a, u) ≡ ∃x, z (a = sense(z) ∧ Loc(x) ∧ u = Θ(x, z, .8, .1))
         ∨ ∃x, y (a = move(x, y) ∧ u = Θ(x, y, .6, .2))
         ∨ ¬∃x, y, z (a = move(x, y) ∨ a = sense(z)) ∧ u = .0;

□oi(a, a') ≡ ∃x, y, z (a = move(x, y) ∧ a' = move(x, z)) ∨ a = a';

initially ∀x (Loc(x) ≡ x = 0);
