# Reading a whole file, once for the tree: the lowest library, below the bytecode loader, the
# vehicle profile, the mission loader, the Lua host and the console, so that each can use it.
add_library(fms_io STATIC read_file.cpp)
fms_warnings(fms_io)
fms_headers(fms_io PART io PUBLIC read_file.h)
