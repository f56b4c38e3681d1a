# Every face of the geofence box is checked, not only x_max: a leg to beyond x_min, y_max or
# y_min is refused with the coordinate that is out, and so is the leg back from there. Legs
# that run a metre inside two faces at once are fine.
TakeoffTo (0, 0, -10) abs
FlyTo (-510, 0, -10) abs   # error@1: the leg from (0, 0, -10) to (-510, 0, -10) leaves the geofence: x = -510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs      # error@1: the leg from (-510, 0, -10) to (0, 0, -10) leaves the geofence: x = -510 m
FlyTo (0, 510, -10) abs    # error@1: the leg from (0, 0, -10) to (0, 510, -10) leaves the geofence: y = 510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs      # error@1: leaves the geofence: y = 510 m
FlyTo (0, -510, -10) abs   # error@1: the leg from (0, 0, -10) to (0, -510, -10) leaves the geofence: y = -510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs      # error@1: leaves the geofence: y = -510 m
FlyTo (-499, 499, -10) abs
FlyTo (499, -499, -10) abs
Land
