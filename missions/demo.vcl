# The demo mission: take off, look around, fly a short box with every transit style, land.
# Coordinates are metres in local NED (x north, y east, z down): z = -10 is 10 m up.
const ALT = -10
waypoint HOME = (0, 0, ALT)
waypoint NE = (20, 20, ALT)

TakeoffTo HOME abs
Hover HOME abs heading=90 deg 3 sec          // face east for three seconds
FlyTo (20, 0, ALT) abs vel 4 mps passby      # round the corner without stopping
FlyTo NE abs vel 4 mps stopover autoheading
MoveTo (0, 20, ALT) abs vel 3 mps heading=180 deg
FlyTo HOME abs
Land
