// A sonar with a uniform prior over three distances: the textbook case for belief update.
// After one reading z, B(Dist(d)) = P(z | d) / sum over d' of P(z | d').
sort D = 1..3;
sort R = 0..4;

fluent Dist(D);

action sense(nature r: R);

def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;

[a] Dist(x) <-> Dist(x);                                  // sensing changes nothing
l(a, u) <-> exists d, r (a = sense(r) & Dist(d) & u = Θ(d, r, .8, .1));

initially uniform { Dist(d) for d in 1..3 };
