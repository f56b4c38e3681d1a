# A relative-frame mission: every leg is an offset from where the vehicle is.
# The vehicle starts wherever it stands; rel offsets are NED (north, east, down).
TakeoffTo (0, 0, -8) rel
FlyTo (15, 0, 0) rel vel 3 mps
FlyTo (0, 15, -4) rel vel 3 mps passby        # climb 4 m on the way east
MoveTo (-15, 0, 0) rel vel 2 mps autoheading
Hover (0, 0, 0) rel heading=-90 deg 2 sec
FlyTo (0, -15, 4) rel vel 3 mps
Land
