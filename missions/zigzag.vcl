# A zig-zag of sharp pass-by corners (150 deg each), then a climbing corner, a pass-by into a
# BankToTurn and a descending pass-by into a Hover. Every corner is a planned turn that passes
# within the pass radius of its waypoint (docs/flight-modes.md, "Pass-by corners").
const ALT = -10

TakeoffTo (0, 0, ALT) abs
FlyTo (30, 8, ALT) abs vel 6 mps passby
FlyTo (0, 16, ALT) abs vel 6 mps passby
FlyTo (30, 24, ALT) abs vel 6 mps passby
FlyTo (0, 32, ALT) abs vel 6 mps passby
FlyTo (20, 40, -16) abs vel 4 mps passby      # climbs 6 m into the next corner
FlyTo (40, 40, -16) abs vel 4 mps passby      # heading north into the turn
BankToTurn 180 deg radius 10 m vel 4 mps      # right turn: ends at (40, 60) heading south
FlyTo (0, 60, ALT) abs vel 4 mps passby       # descends 6 m
Hover (0, 40, ALT) abs 2 sec
FlyTo (0, 0, ALT) abs vel 5 mps stopover
Land
