# A lawn-mower survey of a 60 x 40 m field, rows 10 m apart, every corner pass-by at 6 m/s
# (issue 25): the short 10 m side legs are where a planned turn that does not fit shows.
const ALT = -10
TakeoffTo (0, 0, ALT) abs
FlyTo (60, 0, ALT) abs vel 6 mps passby
FlyTo (60, 10, ALT) abs vel 6 mps passby
FlyTo (0, 10, ALT) abs vel 6 mps passby
FlyTo (0, 20, ALT) abs vel 6 mps passby
FlyTo (60, 20, ALT) abs vel 6 mps passby
FlyTo (60, 30, ALT) abs vel 6 mps passby
FlyTo (0, 30, ALT) abs vel 6 mps passby
FlyTo (0, 40, ALT) abs vel 6 mps passby
FlyTo (60, 40, ALT) abs vel 6 mps stopover
FlyTo (0, 0, ALT) abs
Land
