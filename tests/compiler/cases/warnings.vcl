# Warnings do not reject a mission.
TakeoffTo (0, 0, -10) abs
FlyTo (10, 0, -10) abs passby          # warning@1: FlyTo passby followed by Land
Land
TakeoffTo (0, 0, -10) abs
repeat 3 { }                           # warning@1: the repeat block has no flight commands
Hover (0, 0, -10) abs 1 sec            # warning@1: the mission never lands
