# Every syntax error in a file is reported, each at its own line and column.
# An expectation "error@C: text" means: an error at this line, column C, containing text.
TakeoffTo (0, 0, -10)                  # error@22: expected a frame (abs, rel) after ')'
FlyTo (1, 2, -3) abs vel 12            # error@28: expected a velocity unit (mps, kmps, kmph, fps, knots, mph) after '12'
Fly (1, 2, -3) abs                     # error@1: unknown command 'Fly'
FlyTo (1, 2, -3) abs vel 5 mps passbye # error@32: unexpected 'passbye' after 'mps'
Hover (0, 0, -10) abs                  # error@22: expected a duration (e.g. '30 sec') after 'abs'
Hover (0, 0, -10) abs heading=90 10 sec  # error@34: expected an angle unit (deg, rad) after '90'
BankToTurn 90                          # error@14: expected an angle unit (deg, rad) after '90'
BankToTurn 90 deg radius 10            # error@28: expected a length unit (m, ft) after '10'
Hover (0, 0, -10) abs 10               # error@25: expected a duration unit (sec, min) after '10'
FlyTo (1, 2) abs                       # error@12: expected ',' after '2', found ')'
FlyTo (1, 2, @) abs                    # error@14: unexpected character '@'
TakeoffTo (0, 0, -10) abz              # error@23: expected a frame (abs, rel) after ')', found 'abz' (did you mean 'abs'?)
Land Land                              # error@6: expected a newline or ';' before 'Land'
const = 5                              # error@7: expected a name after 'const', found '='
waypoint W = 5                         # error@14: expected a coordinate: (x, y, z) or a waypoint name after '='
FlyTo (1, 2, -3) abs vel 5 mps vel 6 mps  # error@36: the velocity is given twice
FlyTo (1, 2, -3) abs passby stopover   # error@29: passby and stopover exclude each other
FlyTo (1, 2, -3) abs autoheading heading=0 deg  # error@34: autoheading and heading= exclude each other
}                                      # error@1: unmatched '}'
repeat 2 {                             
  FlyTo (1, 2, -3) abs vel             # error@27: expected a velocity (e.g. '5 mps') after 'vel'
  Hover (1, 2, -3) abs 2 sec             # error@EOF: expected '}' to close the repeat block opened at line 22, found end of file
