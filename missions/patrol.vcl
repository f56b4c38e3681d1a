# A repeat patrol: three laps of a triangle, a check-in hover each lap.
const ALT = -10
waypoint A = (0, 0, ALT)
waypoint B = (20, 10, ALT)
waypoint C = (0, 20, ALT)

TakeoffTo A abs
repeat 3 {
  FlyTo B abs vel 5 mps passby
  FlyTo C abs vel 5 mps passby
  FlyTo A abs vel 4 mps stopover
  Hover A abs 1 sec
}
repeat 2 { FlyTo (5, 0, 0) rel vel 2 mph; FlyTo (-5, 0, 0) rel vel 2 mph }
Land
