"""Scalable domain families for the benchmarks, written out as ordinary dsctl files.

- ``corridor(n)``: the paper's robot in a corridor of n cells, driving from one end to the other
  with a noisy sonar (exact analysis grows with n);
- ``grid(k)``: a k×k grid with noisy moves east and north and a noisy position sensor;
- ``places(k)``: a corridor with k named places at the high level and a goto(p) refinement
  (verify-mapping grows with k);
- ``patrol()``: the paper's robot going near and far forever, for long traces to explain.
"""

from __future__ import annotations

from pathlib import Path

THETA = "def Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0;\n"


def _robot_bat(lo: int, hi: int, start: int) -> str:
    return f"""// the paper's robot in a corridor {lo}..{hi}
sort Dist = {lo - 3}..{hi + 3};
sort Step = -2..2;
sort Reading = {lo - 4}..{hi + 4};
fluent Loc(Dist);
action move(x: Step, nature y: Step);
action sonar(nature z: Reading);
{THETA}
[a] Loc(x) <-> exists y, z (a = move(y, z) & exists l (Loc(l) & x = l + z)) | ~exists y, z (a = move(y, z)) & Loc(x);
Poss(a) <-> exists x, y (a = move(x, y) & (x = 1 | x = -1)) | exists z (a = sonar(z));
l(a, u) <-> exists x, z (a = sonar(z) & Loc(x) & u = Θ(x, z, .8, .1))
          | exists x, y (a = move(x, y) & u = Θ(x, y, .6, .2));
oi(a, a') <-> exists x, y, z (a = move(x, y) & a' = move(x, z)) | a = a';
initially forall x (Loc(x) <-> x = {start});
"""


def corridor(n: int, folder: Path) -> Path:
    """Drive from cell 0 until the robot knows it is in the last three cells."""
    (folder / "corridor.bat").write_text(_robot_bat(0, n - 1, 0), encoding="utf-8")
    prog = f"""theory "corridor.bat";
sonar();
while ~Know(exists x (Loc(x) & x >= {n - 3})) do move(1); sonar() done
"""
    p = folder / "corridor.golog"
    p.write_text(prog, encoding="utf-8")
    return p


def grid(k: int, folder: Path) -> Path:
    """Go east, then north, until the robot knows it is in the top-right 2×2 corner."""
    bat = f"""// a {k}x{k} grid; moves slip with 0.2, the sensor reads each coordinate one off with 0.1 each way
sort C = -2..{k + 1};
sort R = -3..{k + 2};
sort Slip = {{go, stay}};
fluent At(C, C);
action east(nature s: Slip);
action north(nature s: Slip);
action sense(nature rx: R, nature ry: R);
{THETA}
[a] At(x, y) <-> a = east(go) & exists x0 (At(x0, y) & x = x0 + 1) | a = north(go) & exists y0 (At(x, y0) & y = y0 + 1)
              | ~(a = east(go) | a = north(go)) & At(x, y);
l(a, u) <-> (a = east(go) | a = north(go)) & u = .8 | (a = east(stay) | a = north(stay)) & u = .2
          | exists x, y, rx, ry (a = sense(rx, ry) & At(x, y) & u = Θ(x, rx, .8, .1) * Θ(y, ry, .8, .1));
oi(a, a') <-> exists s, t (a = east(s) & a' = east(t) | a = north(s) & a' = north(t)) | a = a';
initially At(0, 0);
"""
    (folder / "grid.bat").write_text(bat, encoding="utf-8")
    prog = f"""theory "grid.bat";
sense();
while ~Know(exists x, y (At(x, y) & x >= {k - 2})) do east(); sense() done;
while ~Know(exists x, y (At(x, y) & y >= {k - 2})) do north(); sense() done
"""
    p = folder / "grid.golog"
    p.write_text(prog, encoding="utf-8")
    return p


def places(k: int, folder: Path) -> Path:
    """k places of three cells each, four cells apart; the mapping's goto(p) senses and moves until
    the robot knows it is at p, choosing the direction by what it knows."""
    hi = 4 * k - 2
    (folder / "low.bat").write_text(_robot_bat(0, hi, 1), encoding="utf-8")
    (folder / "high.bat").write_text(
        f"""sort Place = 1..{k};
fluent At(Place);
action goto(p: Place);
[a] At(p) <-> a = goto(p) | ~exists q (a = goto(q)) & At(p);
initially forall p (At(p) <-> p = 1);
""",
        encoding="utf-8",
    )
    inside = "exists x (Loc(x) & 4 * p - 4 <= x & x <= 4 * p - 2)"
    (folder / "places.map").write_text(
        f"""high "high.bat";
low "low.bat";
fluent At(p) |-> {inside};
action goto(p) |->
  sonar();
  while ~Know({inside}) do
    if Know(exists x (Loc(x) & x < 4 * p - 4)) then move(1)
    elif Know(exists x (Loc(x) & x > 4 * p - 2)) then move(-1)
    fi;
    sonar()
  done
""",
        encoding="utf-8",
    )
    return folder / "places.map"


def patrol(folder: Path) -> Path:
    """The paper's robot, going near and far for ever (for long traces)."""
    (folder / "robot.bat").write_text(_robot_bat(-7, 17, 3), encoding="utf-8")
    (folder / "goto.bat").write_text(
        """sort Place = {near, far};
fluent At(Place);
action goto(l: Place);
[a] At(l) <-> a = goto(l) | ~exists x (a = goto(x)) & At(l);
initially forall l ~At(l);
""",
        encoding="utf-8",
    )
    (folder / "goto.map").write_text(
        """high "goto.bat";
low "robot.bat";
fluent At(l) |-> (l = near & exists x (Loc(x) & x <= 2) | l = far & exists x (Loc(x) & x > 5));
action goto(x) |->
  sonar();
  if x = near then while ~Know(exists x (Loc(x) & x <= 2)) do move(-1); sonar() done
  elif x = far then while ~Know(exists x (Loc(x) & x > 5)) do move(1); sonar() done
  fi
""",
        encoding="utf-8",
    )
    p = folder / "patrol.golog"
    p.write_text('mapping "goto.map";\nwhile true do goto(near); goto(far) done\n', encoding="utf-8")
    return p
