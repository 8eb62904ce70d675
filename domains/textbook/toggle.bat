// A noisy toggle: flip() works with probability 0.9 (nature's choice ok), look() reads the light
// exactly. Known to be off at first.
sort Outcome = {yes, no};
sort Reading = {on, off};

fluent On;

action flip(nature ok: Outcome);
action look(nature r: Reading);

[a] On <-> a = flip(yes) & ~On | ~(a = flip(yes)) & On;
l(a, u) <-> a = flip(yes) & u = .9 | a = flip(no) & u = .1
          | a = look(on) & On & u = 1 | a = look(on) & ~On & u = 0
          | a = look(off) & ~On & u = 1 | a = look(off) & On & u = 0;
oi(a, a') <-> exists x, y (a = flip(x) & a' = flip(y)) | a = a';

initially ~On;
