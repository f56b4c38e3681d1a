# A lawn-mower survey of a 30 m x 24 m field at 12 m, passing by the turn points.
const ALT = -12
const LEG = 30
const SPACING = 8

TakeoffTo (0, 0, ALT) abs
FlyTo (LEG, 0, ALT) abs vel 5 mps passby
FlyTo (LEG, SPACING, ALT) abs vel 3 mps passby
FlyTo (0, SPACING, ALT) abs vel 5 mps passby
FlyTo (0, 2 * SPACING, ALT) abs vel 3 mps passby
FlyTo (LEG, 2 * SPACING, ALT) abs vel 5 mps passby
FlyTo (LEG, 3 * SPACING, ALT) abs vel 3 mps passby
FlyTo (0, 3 * SPACING, ALT) abs vel 5 mps stopover
Hover (0, 3 * SPACING, ALT) abs 2 sec
FlyTo (0, 0, ALT) abs vel 10 knots
Land
