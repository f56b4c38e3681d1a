# The geofence is checked on the path the flight modes fly (compiler/reference_check.cpp): along
# bank-to-turn arcs and on every lap of a repeat, not only at the waypoints. A breach is reported
# once, at its farthest point outside, on the command flying it.
TakeoffTo (480, 0, -10) abs
FlyTo (490, 0, -10) abs heading=0 deg
BankToTurn 180 deg radius 20 m vel 5 mps   # error@1: the vehicle leaves the geofence at (510, 20.0007, -10) during this BankToTurn: x = 510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs
repeat 10 {
  FlyTo (60, 0, 0) rel vel 5 mps           # error@3: leaves the geofence at (539.999, 0, -10) during this FlyTo (on lap 9 of the repeat at line 8): x = 539.999 m is outside [-500, 500]
}
Land
