// Σ_pick: the high-level theory of the gripper. No noise, no sensing: pick takes the object up in
// one action, drop puts it down.

fluent Holding;

action pick();
action drop();

// pick makes the gripper hold the object, drop empties it.
□[a] Holding ≡ a = pick() ∨ Holding ∧ a ≠ drop();

// Both are always possible: picking with a full gripper keeps it full, dropping with an empty one
// leaves it empty (as grasp and drop do below).
□Poss(a) ≡ ⊤;

// Nothing is noisy.
□l(a, u) ≡ u = 1;

□oi(a, a') ≡ a = a';

// Initially the gripper is empty.
initially ¬Holding;
