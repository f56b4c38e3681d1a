# Every face of the geofence box is checked, not only x_max: a target beyond x_min, y_max or
# y_min is refused with the coordinate that is out; the leg back from there is not reported
# again (one diagnostic for one mistake). Legs that run a metre inside two faces at once are
# fine.
TakeoffTo (0, 0, -10) abs
FlyTo (-510, 0, -10) abs   # error@1: the target (-510, 0, -10) is outside the geofence: x = -510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs
FlyTo (0, 510, -10) abs    # error@1: the target (0, 510, -10) is outside the geofence: y = 510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs
FlyTo (0, -510, -10) abs   # error@1: the target (0, -510, -10) is outside the geofence: y = -510 m is outside [-500, 500]
FlyTo (0, 0, -10) abs
FlyTo (-499, 499, -10) abs
FlyTo (499, -499, -10) abs
Land
