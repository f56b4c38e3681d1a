# A rejected value does not feed the next check: after a command is rejected, what depends on
# where the vehicle is is checked again from the next abs target (docs/vcl.md).
const ALT = -10
TakeoffTo (0, 0, ALT) abs
FlyTo (20, 20, 10) abs                 # error@1: altitude -10 m (z = 10) is below the floor of 2 m
FlyTo (0, 0, -1) rel                   # (not "altitude -9 m (z = 9)": that would quote the rejected z)
FlyTo (20, 20, ALT) abs
FlyTo (600, 0, ALT) abs                # error@1: the target (600, 0, -10) is outside the geofence: x = 600 m is outside [-500, 500]
FlyTo (0, 0, 15) rel                   # (not "altitude -5 m (z = 5)": that would start from the rejected target)
FlyTo (0, 0, ALT) abs
MoveTo (400, 0, 5 * ALT) abs vel 40 mps  # error@34: velocity 40 m/s exceeds the vehicle's maximum speed of 10 m/s
FlyTo (0, 0, 45) rel                   # (not "altitude -35 m": the rejected MoveTo did not stay at z = -10)
FlyTo (0, 0, ALT) abs
Land
TakeoffTo (0, 0, ALTT) abs             # error@18: unknown name 'ALTT' (did you mean 'ALT'?)
FlyTo (10, 0, ALT) abs                 # (not "FlyTo after Land": the rejected TakeoffTo is there)
Land
