# Two-vehicle crossing, vehicle 2: east to west through the origin at 10 m, head-on to vehicle 1.
TakeoffTo (0, 15, -10) abs
FlyTo (0, -15, -10) abs vel 3 mps
Land
