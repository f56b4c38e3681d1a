TakeoffTo (0, 0, -3) rel
FlyTo (10, 0, 0) rel vel 200 mps
Land
