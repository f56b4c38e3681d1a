# A short hop for the console's tests: up 3 m, hover a second, down.
TakeoffTo (0, 0, -3) rel
Hover (0, 0, 0) rel 1 sec
Land
