// Σ_hold: the high-level theory of the gripper with preconditions. pick takes the object up when the
// gripper is empty, drop puts it down when it holds the object: drop becomes possible only after a
// pick, so a check of drop from the initial state says nothing about its error.

fluent Holding;

action pick();
action drop();

// pick makes the gripper hold the object, drop empties it.
□[a] Holding ≡ a = pick() ∨ Holding ∧ a ≠ drop();

// pick only with an empty gripper, drop only with a full one.
□Poss(a) ≡ a = pick() ∧ ¬Holding ∨ a = drop() ∧ Holding;

// Nothing is noisy.
□l(a, u) ≡ u = 1;

□oi(a, a') ≡ a = a';

// Initially the gripper is empty.
initially ¬Holding;
