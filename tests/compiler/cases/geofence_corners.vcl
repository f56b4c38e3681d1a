# A mode that starts while the vehicle still moves (after a pass-by or a turn) swings out
# past the corner before it settles on its leg; Land brakes to a stop first; a turn after a
# pass-by follows the course, not the nose. Each is checked against the geofence.
TakeoffTo (400, 0, -10) abs
FlyTo (488, 0, -10) abs vel 5 mps passby
FlyTo (488, 100, -10) abs   # error@1: from 5 m/s, the vehicle swings out to about (500.346, 0), outside the geofence: x = 500.346 m is outside [-500, 500]
FlyTo (400, 100, -10) abs vel 5 mps stopover
FlyTo (488, 100, -10) abs vel 5 mps stopover
FlyTo (488, 200, -10) abs
FlyTo (400, 200, -10) abs vel 3 mps passby
FlyTo (485, 200, -10) abs vel 3 mps passby
FlyTo (485, 300, -10) abs
FlyTo (400, 300, -10) abs
FlyTo (492, 300, -10) abs vel 5 mps passby   # warning@1: FlyTo passby followed by Land
Land                         # error@1: braking from 5 m/s to land, the vehicle stops at (500.333, 300), outside the geofence
TakeoffTo (0, 0, -10) rel
FlyTo (400, 300, -10) abs
FlyTo (485, 300, -10) abs vel 5 mps passby heading=90 deg
BankToTurn 180 deg radius 20 m vel 5 mps   # error@1: the turn's arc (radius 20 m around (485, 320)) leaves the geofence: x = 505 m is outside [-500, 500]
FlyTo (400, 400, -10) abs
Land
