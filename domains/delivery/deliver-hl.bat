// Σ_post: the high-level theory of the delivery robot. No noise, no sensing: the robot goes to a
// room, picks an object up or puts it down in one action each.

sort Room = {mailroom, hall, office};
sort Obj = {letter, parcel};

fluent At(Room);            // the robot is in the room
fluent Holding(Obj);        // the robot holds the object
fluent In(Obj, Room);       // the object lies in the room

action goto(r: Room);
action pick(o: Obj);
action drop(o: Obj);

// goto(r) takes the robot to r and out of every other room.
□[a] At(r) ≡ a = goto(r) ∨ ¬∃r2 (a = goto(r2)) ∧ At(r);

// pick(o) takes o into the gripper; drop(o) takes it out.
□[a] Holding(o) ≡ a = pick(o) ∨ Holding(o) ∧ a ≠ drop(o);

// drop(o) puts o into the room the robot is in; pick(o) takes it out of its room.
□[a] In(o, r) ≡ a = drop(o) ∧ At(r) ∨ In(o, r) ∧ a ≠ pick(o);

// The robot can always go to a room; it can pick o up with an empty gripper in o's room, and put
// down what it holds.
□Poss(a) ≡ ∃r (a = goto(r))
         ∨ ∃o (a = pick(o) ∧ ¬∃o2 Holding(o2) ∧ ∃r (At(r) ∧ In(o, r)))
         ∨ ∃o (a = drop(o) ∧ Holding(o));

// Nothing is noisy.
□l(a, u) ≡ u = 1;

□oi(a, a') ≡ a = a';

// The robot is in the mailroom with the letter; the parcel is in the hall.
initially At(mailroom) ∧ In(letter, mailroom) ∧ In(parcel, hall);
