# Name, value and mission-structure errors, with the default vehicle profile.
const ALT = -10
const ALT = -12                        # error@7: 'ALT' is already defined (at line 2)
waypoint P = (10, 0, ALT)
FlyTo P abs                            # error@1: the first flight command must be TakeoffTo, not FlyTo
TakeoffTo (0, 0, ALTT) abs             # error@18: unknown name 'ALTT' (did you mean 'ALT'?)
TakeoffTo (0, 0, P) abs                # error@18: 'P' is a waypoint, not a number
TakeoffTo ALT abs                      # error@11: 'ALT' is a constant, not a waypoint
TakeoffTo Q abs                        # error@11: unknown waypoint 'Q'
TakeoffTo (0, 0, ALT) abs
Hover (0, 0, ALT) abs 0 sec            # error@23: the duration must be positive, got 0
Hover (0, 0, ALT) abs -2 min           # error@23: the duration must be positive, got -2
FlyTo (0, 0, ALT) abs vel 0 mps        # error@27: the velocity must be positive, got 0
FlyTo (0, 0, ALT) abs vel 30 mps       # error@27: velocity 30 m/s exceeds the vehicle's maximum speed of 10 m/s
FlyTo (0, 0, 10 / (2 - 2)) abs         # error@19: division by zero
BankToTurn 0 deg                       # error@12: a heading change of 0 turns nothing
BankToTurn 90 deg radius -3 m          # error@26: the radius must be positive, got -3
BankToTurn 90 deg radius 2 m vel 6 mps # error@26: radius 2 m is tighter than the vehicle can turn at 6 m/s
repeat 0 { Hover (0, 0, ALT) abs 1 sec }   # error@8: a repeat count must be a positive integer, got 0
repeat 1.5 { Hover (0, 0, ALT) abs 1 sec } # error@8: a repeat count must be a positive integer, got 1.5
repeat 2 { const K = 1 }               # error@12: const declarations belong at the top level
FlyTo (0, 0, 5) abs                    # error@1: altitude -5 m (z = 5) is below the floor of 2 m; z points down (NED): 5 m above the ground is z = -5
FlyTo (0, 0, -200) abs                 # error@1: altitude 200 m (z = -200) is above the ceiling of 120 m
FlyTo (600, 0, ALT) abs                # error@1: the target (600, 0, -10) is outside the geofence: x = 600 m is outside [-500, 500]
Land
FlyTo (0, 0, ALT) abs                  # error@1: FlyTo after Land: the vehicle is on the ground; only TakeoffTo may follow Land
