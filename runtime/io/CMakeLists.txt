# Reading and writing a whole file, once for the tree: the lowest library, below the bytecode
# loader, the vehicle profile, the mission loader, the Lua host, the console and the reports, so
# that each can use it.
add_library(fms_io STATIC read_file.cpp write_file.cpp)
target_link_libraries(fms_io PUBLIC fms_result)
fms_warnings(fms_io)
fms_headers(fms_io PART io PUBLIC read_file.h write_file.h)
