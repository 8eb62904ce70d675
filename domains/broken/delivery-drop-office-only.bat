// Σ_post with a precondition that lets the robot put things down only in the office. (Used by
// delivery-drop-office-only.map.)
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
□[a] In(o, r) ≡ a = drop(o) ∧ At(r) ∨ In(o, r) ∧ a ≠ pick(o);
□Poss(a) ≡ ∃r (a = goto(r))
         ∨ ∃o (a = pick(o) ∧ ¬∃o2 Holding(o2) ∧ ∃r (At(r) ∧ In(o, r)))
         ∨ ∃o (a = drop(o) ∧ Holding(o) ∧ At(office));
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially At(mailroom) ∧ In(letter, mailroom) ∧ In(parcel, hall);
