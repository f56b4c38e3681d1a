# fms_peg: the pursuit-evasion game of Section 4 (grid, rules, evader map, features, the game
# itself, PEGASUS search over threads and MPI ranks). fms_peg_script plays it with Lua scripts.
find_package(NLopt QUIET CONFIG)
if(NOT TARGET NLopt::nlopt)
  pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
  add_library(NLopt::nlopt ALIAS PkgConfig::NLOPT)
endif()
find_package(MPI COMPONENTS CXX)

add_library(fms_peg STATIC grid.cpp rules.cpp filter.cpp features.cpp game.cpp planner.cpp search.cpp)
fms_warnings(fms_peg)
fms_headers(fms_peg PART peg PUBLIC game.h grid.h rules.h filter.h features.h planner.h search.h)
target_link_libraries(fms_peg PUBLIC Threads::Threads PRIVATE NLopt::nlopt)
if(MPI_CXX_FOUND)
  target_link_libraries(fms_peg PRIVATE MPI::MPI_CXX)
  target_compile_definitions(fms_peg PRIVATE FMS_HAVE_MPI=1)
endif()

add_library(fms_peg_script STATIC script_policy.cpp game_flags.cpp)
fms_warnings(fms_peg_script)
fms_headers(fms_peg_script PART peg PUBLIC script_policy.h game_flags.h)
target_link_libraries(fms_peg_script PUBLIC fms_peg fms_script PRIVATE fms_cli fms_io nlohmann_json::nlohmann_json)

# fms_peg_flight: the game flown on the vehicle host (fms peg fly, the console's peg commands).
add_library(fms_peg_flight STATIC flight.cpp flight_args.cpp flight_run.cpp flight_svg.cpp)
fms_warnings(fms_peg_flight)
fms_headers(fms_peg_flight PART peg PUBLIC flight.h ONLY flight.h require.h)
target_link_libraries(fms_peg_flight PUBLIC fms_peg_script fms_host nlohmann_json::nlohmann_json PRIVATE fms_cli fms_report)
