# The survey that flew loops off its field (issue 25): a 60 x 40 m field, rows 10 m apart,
# every corner passed by at 6 m/s. With lawnmower_fence.json (a fence 10 m outside the field)
# vclc --check accepts it and the flight stays on its rows.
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
Land
