# A bank-to-turn circuit: two straights joined by coordinated 180-degree turns.
TakeoffTo (0, 0, -15) abs
FlyTo (0, 0, -15) abs heading=0 deg           # face north before the first straight
FlyTo (25, 0, -15) abs vel 4 mps passby
BankToTurn 180 deg radius 12 m vel 4 mps      # right turn: ends 24 m east, heading south
FlyTo (0, 24, -15) abs vel 4 mps passby
BankToTurn 180 deg 12 m 4 mps                 # Figure 5 lets both keywords be left out
FlyTo (0, 0, -15) abs vel 3 mps stopover
BankToTurn -90 deg radius 40 ft vel 8 kmps    # a left turn; kmps means km/h (see docs/vcl.md)
Hover (0, 0, -15) abs 2 sec
Land
