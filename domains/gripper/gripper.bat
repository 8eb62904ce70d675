// Σ_grip: a noisy gripper (low level). The gripper closes on an object and holds it (ok) or
// slips (slip), and the agent cannot tell which happened; a holding sensor reads yes or no and is
// right with 0.9 either way, so the agent never knows whether it holds the object. drop() opens
// the gripper, always.

sort Grip = {ok, slip};     // nature's choice for a grasp
sort Reading = {yes, no};   // what the holding sensor says

fluent Holding;

action grasp(nature g: Grip);
action sense(nature r: Reading);
action drop();

// A grasp that works picks the object up; a slip leaves the gripper as it was; drop empties it.
□[a] Holding ≡ a = grasp(ok) ∨ Holding ∧ a ≠ drop();

// Every action is always possible.
□Poss(a) ≡ ⊤;

// A grasp works with 0.8; the sensor is right with 0.9, whether the gripper holds or not.
□l(a, u) ≡ a = grasp(ok) ∧ u = .8 ∨ a = grasp(slip) ∧ u = .2
         ∨ a = sense(yes) ∧ Holding ∧ u = .9 ∨ a = sense(no) ∧ Holding ∧ u = .1
         ∨ a = sense(yes) ∧ ¬Holding ∧ u = .1 ∨ a = sense(no) ∧ ¬Holding ∧ u = .9
         ∨ a = drop() ∧ u = 1;

// The agent cannot tell a grasp that worked from one that slipped.
□oi(a, a') ≡ ∃g, h (a = grasp(g) ∧ a' = grasp(h)) ∨ a = a';

// Initially the gripper is empty, and the agent knows it.
initially ¬Holding;
