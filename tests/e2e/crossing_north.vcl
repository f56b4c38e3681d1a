# Two-vehicle crossing, vehicle 1: west to east through the origin at 10 m.
TakeoffTo (0, -15, -10) abs
FlyTo (0, 15, -10) abs vel 3 mps
Land
