# Two hops: take off, land 10 m north, take off again from the ground there, land back home.
TakeoffTo (0, 0, -5) abs
FlyTo (10, 0, -5) abs vel 3 mps
Land
TakeoffTo (10, 0, -5) abs
FlyTo (0, 0, -5) abs vel 3 mps
Land
