# fms_peg: the pursuit-evasion game's grid, planner view and geometry (Section 4 of the paper).
add_library(fms_peg STATIC grid.cpp)
fms_warnings(fms_peg)
target_include_directories(fms_peg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
