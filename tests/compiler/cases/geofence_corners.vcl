# A pass-by is flown as a planned turn tangent to both legs (runtime/flight/corner.h), and that
# turn, not the waypoint it cuts, is checked against the geofence; Land brakes to a stop first;
# a turn after a pass-by follows the course, not the nose. Each is checked on the path the flight
# modes fly (compiler/reference_check.cpp), and a breach is reported on the command flying it.
TakeoffTo (400, 0, -10) abs
FlyTo (488, 0, -10) abs vel 5 mps passby
FlyTo (488, 100, -10) abs   # the turn stays at x <= 488: no swing past the corner any more
FlyTo (400, 100, -10) abs vel 5 mps passby
FlyTo (501, 100, -10) abs vel 5 mps passby   # a U-turn reverses 2.5 m short of x = 501
FlyTo (400, 100, -10) abs vel 5 mps stopover
FlyTo (400, 150, -10) abs vel 5 mps passby
FlyTo (501, 150, -10) abs vel 5 mps passby   # error@1: the target (501, 150, -10) is outside the geofence: x = 501 m is outside [-500, 500]; its pass-by turn leaves the fence at (500.909, 154.296, -10)
FlyTo (499, 250, -10) abs
FlyTo (400, 100, -10) abs vel 5 mps stopover
FlyTo (488, 100, -10) abs vel 5 mps stopover
FlyTo (488, 200, -10) abs
FlyTo (400, 200, -10) abs vel 3 mps passby
FlyTo (485, 200, -10) abs vel 3 mps passby
FlyTo (485, 300, -10) abs
FlyTo (400, 300, -10) abs
FlyTo (496, 300, -10) abs vel 5 mps passby   # warning@1: FlyTo passby followed by Land
Land                         # error@1: leaves the geofence at (501.5, 300, -9.99979) during this Land: x = 501.5 m
TakeoffTo (0, 0, -10) rel
FlyTo (400, 300, -10) abs
FlyTo (485, 300, -10) abs vel 5 mps passby heading=90 deg
BankToTurn 180 deg radius 20 m vel 5 mps   # error@1: the vehicle leaves the geofence at (505.166, 320.084, -10) during this BankToTurn: x = 505.166 m is outside [-500, 500]
FlyTo (400, 400, -10) abs
Land
