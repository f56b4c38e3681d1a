# The geofence is checked along bank-to-turn arcs and on every lap of a repeat, not only at
# the waypoints.
TakeoffTo (480, 0, -10) abs
FlyTo (490, 0, -10) abs heading=0 deg
BankToTurn 180 deg radius 20 m vel 5 mps   # error@1: the turn's arc (radius 20 m around (490, 20)) leaves the geofence: x = 510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs
repeat 10 {
  FlyTo (60, 0, 0) rel vel 5 mps           # error@3: leaves the geofence: x = 540 m is outside [-500, 500] (on lap 9 of the repeat at line 7)
}
Land
