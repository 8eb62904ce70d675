// The paper's robot with a functional fluent: loc is the distance to the wall (sugar for a
// relational fluent with exactly one value), and the likelihoods as equations l(A(x)) = term.
sort Dist = -10..20;
sort Step = -2..2;
sort Reading = -11..21;
fluent loc: Dist;
action move(x: Step, nature y: Step);
action sonar(nature z: Reading);
def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;
[a] loc = x <-> exists y, z (a = move(y, z) & x = loc + z) | ~exists y, z (a = move(y, z)) & loc = x;
Poss(a) <-> exists x, y (a = move(x, y) & (x = 1 | x = -1)) | exists z (a = sonar(z));
l(move(x, y)) = Θ(x, y, .6, .2);
l(sonar(z)) = Θ(loc, z, .8, .1);
oi(a, a') <-> exists x, y, z (a = move(x, y) & a' = move(x, z)) | a = a';
initially loc = 3;
