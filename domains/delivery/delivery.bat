// Σ_deliver: a noisy mail-delivery robot (low level).
// A corridor of cells 0..5 is cut into three rooms: the mailroom (cells 0-1), the hall (2-3)
// and the office (4-5). Two objects, a letter and a parcel, each lie in a room (on its shelf) or
// are held.
//   move(x, y): the robot means to go one cell (x = 1 or -1) and really goes y (nature's choice:
//               as meant, not at all, or one cell too far);
//   loc(z):     a position sensor reads z (nature's choice: right, or one cell off);
//   grasp(o, g): the gripper closes on o and holds it (g = ok) or slips (g = slip); the agent
//               cannot tell which happened;
//   feel(o, h): an exact touch sensor says whether o is in the gripper (h = held) or not (empty);
//   drop(o):    the robot puts o down in the room it is in.

sort Cell = 0..5;           // where the robot (and an object put down) can be
sort Step = {-1, 1};        // how far a move means to go: one cell left or right
sort Disp = -2..2;          // how far a move really goes
sort Reading = -1..6;       // what the position sensor can read: a cell, off by at most one
sort Room = {mailroom, hall, office};
sort Obj = {letter, parcel};
sort Grip = {ok, slip};
sort Touch = {held, empty};

fluent Pos(Cell);           // the robot is in this cell
fluent ObjIn(Obj, Room);    // the object lies in this room
fluent Holding(Obj);        // the robot holds the object

action move(x: Step, nature y: Disp);
action loc(nature z: Reading);
action grasp(o: Obj, nature g: Grip);
action feel(o: Obj, nature h: Touch);
action drop(o: Obj);

// The room a cell belongs to, and the first and last cells of a room.
def room(c) := if c <= 1 then mailroom elif c <= 3 then hall else office;
def first(r) := if r = mailroom then 0 elif r = hall then 2 else 4;
def last(r) := if r = mailroom then 1 elif r = hall then 3 else 5;
// Θ(u, v, c, d): c if u = v, d if they differ by one, 0 otherwise.
def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;
// A cell inside the corridor.
def inside(c) := 0 <= c & c <= 5;

// The robot is at x if a move took it there from p; no other action moves it.
□[a] Pos(x) ≡ ∃y, z (a = move(y, z) ∧ ∃p (Pos(p) ∧ x = p + z))
           ∨ ¬∃y, z (a = move(y, z)) ∧ Pos(x);

// A successful grasp picks o up; a drop puts it down.
□[a] Holding(o) ≡ a = grasp(o, ok) ∨ Holding(o) ∧ a ≠ drop(o);

// o lies in r if it was dropped there (where the robot is), or lay there and was not picked up.
□[a] ObjIn(o, r) ≡ a = drop(o) ∧ ∃p (Pos(p) ∧ room(p) = r) ∨ ObjIn(o, r) ∧ a ≠ grasp(o, ok);

// A move goes one cell and must not aim at the walls; it can overshoot only where there is room.
// Sensing is always possible. The gripper must be empty and the object in the robot's room.
// Only a held object can be put down.
□Poss(a) ≡ ∃x, y (a = move(x, y) ∧ (x = 1 ∨ x = -1) ∧ ∃p (Pos(p) ∧ inside(p + x) ∧ inside(p + y))
                   ∧ (y = 0 ∨ y = x ∨ y = 2 * x))
         ∨ ∃z (a = loc(z))
         ∨ ∃o, g (a = grasp(o, g) ∧ ¬∃o2 Holding(o2)
                   ∧ ∃p (Pos(p) ∧ ObjIn(o, room(p))))
         ∨ ∃o, h (a = feel(o, h))
         ∨ ∃o (a = drop(o) ∧ Holding(o));

// A move goes as meant with 0.7, stays put with 0.2 and overshoots with 0.1 (where it cannot
// overshoot, it goes as meant with 0.8). The sensor reads right with 0.8 and one off with 0.1 each.
// A grasp holds with 0.7. The touch sensor is exact; drop is not noisy.
□l(a, u) ≡ ∃x, y (a = move(x, y) ∧ ∃p (Pos(p) ∧
                   (y = x ∧ inside(p + 2 * x) ∧ u = .7 ∨ y = x ∧ ¬inside(p + 2 * x) ∧ u = .8
                    ∨ y = 0 ∧ u = .2 ∨ y = 2 * x ∧ u = .1
                    ∨ y ≠ 0 ∧ y ≠ x ∧ y ≠ 2 * x ∧ u = 0)))
         ∨ ∃z (a = loc(z) ∧ ∃p (Pos(p) ∧ u = Θ(p, z, .8, .1)))
         ∨ ∃o (a = grasp(o, ok) ∧ u = .7 ∨ a = grasp(o, slip) ∧ u = .3)
         ∨ ∃o, h (a = feel(o, h) ∧ (h = held ∧ Holding(o) ∨ h = empty ∧ ¬Holding(o)) ∧ u = 1
                  ∨ a = feel(o, h) ∧ ¬(h = held ∧ Holding(o) ∨ h = empty ∧ ¬Holding(o)) ∧ u = 0)
         ∨ ∃o (a = drop(o)) ∧ u = 1;

// The robot cannot tell how far it really moved, nor whether the gripper slipped.
□oi(a, a') ≡ ∃x, y, z (a = move(x, y) ∧ a' = move(x, z))
           ∨ ∃o, g, g2 (a = grasp(o, g) ∧ a' = grasp(o, g2))
           ∨ a = a';

// Initially the robot is somewhere in the mailroom (it does not know which cell), the letter
// lies in the mailroom, the parcel in the hall, and the gripper is empty.
initially uniform { Pos(x) ∧ ObjIn(letter, mailroom) ∧ ObjIn(parcel, hall) for x in 0..1 };
