# Every command, option, unit and frame of Figure 5 (no expectations: compiles cleanly).
# Keywords and units are case-insensitive; ';' also ends a statement.
const ALT = -10
waypoint W = (10, 10, ALT)
TAKEOFFTO (0, 0, ALT) ABS
takeoffto (0, 0, -2) rel
Hover (0, 0, ALT) abs 2 sec
Hover (0, 0, 0) rel heading=90 deg 0.5 min
Hover W abs heading=1.5 rad 1 sec
FlyTo W abs
FlyTo (20, 0, ALT) abs vel 5 mps passby autoheading
FlyTo (20, 20, ALT) abs vel 18 kmps stopover heading=45 deg
FlyTo (0, 20, ALT) abs vel 18 kmph
FlyTo (0, 0, 0) rel vel 10 fps heading=-30 deg passby
FlyTo (0, 0, ALT) abs vel 8 knots; FlyTo (5, 0, ALT) abs vel 10 mph
MoveTo (10, 0, ALT) abs
MoveTo (0, 5, 0) rel vel 2 mps autoheading
MoveTo (0, 0, ALT) abs heading=0 rad vel 3 mps
BankToTurn 90 deg
BankToTurn -90 deg radius 15 m
BankToTurn 45 deg 50 ft vel 4 mps
BankToTurn 1 rad 20 m 3 mps
BankToTurn 30 deg vel 3 mps radius 15 m
FlyTo (0, 0, -(5 + 2 * 2.5)) abs vel 2 * (1 + 1) mps
repeat 2 {
  FlyTo (2, 0, 0) rel; FlyTo (-2, 0, 0) rel
  repeat 2 { Hover (0, 0, 0) rel 1 sec }
}
Land
