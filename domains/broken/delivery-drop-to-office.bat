// Σ_post whose successor state axiom for In says that whatever is put down lands in the office,
// wherever the robot is. (Used by delivery-drop-to-office.map.)
sort Room = {mailroom, hall, office};
sort Obj = {letter, parcel};
fluent At(Room);
fluent Holding(Obj);
fluent In(Obj, Room);
action goto(r: Room);
action pick(o: Obj);
action drop(o: Obj);
□[a] At(r) ≡ a = goto(r) ∨ ¬∃r2 (a = goto(r2)) ∧ At(r);
□[a] Holding(o) ≡ a = pick(o) ∨ Holding(o) ∧ a ≠ drop(o);
□[a] In(o, r) ≡ a = drop(o) ∧ r = office ∨ In(o, r) ∧ a ≠ pick(o);
□Poss(a) ≡ ∃r (a = goto(r))
         ∨ ∃o (a = pick(o) ∧ ¬∃o2 Holding(o2) ∧ ∃r (At(r) ∧ In(o, r)))
         ∨ ∃o (a = drop(o) ∧ Holding(o));
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially At(mailroom) ∧ In(letter, mailroom) ∧ In(parcel, hall);
