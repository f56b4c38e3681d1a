# One diagnostic for one mistake (docs/vcl.md, "One mistake, one diagnostic"): a repeat block
# that never closes is reported at the end of the file, and the ten mistakes inside it are still
# reported, each once, on its own line; its laps are not flown.
const ALT = -10
TakeoffTo (0, 0, ALT) abs
repeat 2 {
  FlyTo (10, 0, ALT) abs
  FlyTo (20, 0, ALT) abs vel 30 mps        # error@30: velocity 30 m/s exceeds the vehicle's maximum speed of 10 m/s
  FlyTo (20, 10, ALTT) abs                 # error@18: unknown name 'ALTT' (did you mean 'ALT'?)
  Hover (20, 10, ALT) abs 0 sec            # error@27: the duration must be positive, got 0
  FlyTo (20, 10, 10) abs                   # error@3: altitude -10 m (z = 10) is below the floor of 2 m
  FlyTo (600, 10, ALT) abs                 # error@3: the target (600, 10, -10) is outside the geofence: x = 600 m is outside [-500, 500]
  BankToTurn 0 deg                         # error@14: a heading change of 0 turns nothing
  FlyTo (0, 0, ALT) abs passby stopover    # error@32: passby and stopover exclude each other
  FlyTo (0, 0, ALT) abs vel 5              # error@30: expected a velocity unit
  FlyTo (0, 0, ALT / 0) abs                # error@22: division by zero
  const K = 2                              # error@3: const declarations belong at the top level, not inside repeat
  FlyTo (0, 0, ALT) abs
Land                                       # error@EOF: expected '}' to close the repeat block opened at line 6, found end of file
