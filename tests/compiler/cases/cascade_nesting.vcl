# Seventeen nested repeats: the innermost is one too deep, and that is the one diagnostic; the
# sixteen blocks it empties are not warned about as empty.
TakeoffTo (0, 0, -10) abs
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {
repeat 2 {   # error@1: repeat blocks nested deeper than 16
  FlyTo (5, 0, -10) abs
}
}
}
}
}
}
}
}
}
}
}
}
}
}
}
}
}
Land
