# fms_peg: the pursuit-evasion game of Section 4 (grid, evader map, features, the game itself,
# PEGASUS search over threads and MPI ranks). fms_peg_script plays it with Lua scripts.
find_package(NLopt QUIET CONFIG)
if(NOT TARGET NLopt::nlopt)
  pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
  add_library(NLopt::nlopt ALIAS PkgConfig::NLOPT)
endif()
find_package(MPI COMPONENTS CXX)

add_library(fms_peg STATIC grid.cpp game.cpp search.cpp)
fms_warnings(fms_peg)
target_include_directories(fms_peg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fms_peg PUBLIC Threads::Threads PRIVATE NLopt::nlopt)
if(MPI_CXX_FOUND)
  target_link_libraries(fms_peg PRIVATE MPI::MPI_CXX)
  target_compile_definitions(fms_peg PRIVATE FMS_HAVE_MPI=1)
endif()

add_library(fms_peg_script STATIC script_policy.cpp)
fms_warnings(fms_peg_script)
target_link_libraries(fms_peg_script PUBLIC fms_peg fms_script PRIVATE nlohmann_json::nlohmann_json)

# fms_peg_flight: the game flown on the vehicle host (fms peg fly, the console's peg commands).
if(EXISTS ${PROJECT_SOURCE_DIR}/runtime/host/CMakeLists.txt)
  add_library(fms_peg_flight STATIC flight.cpp flight_args.cpp)
  fms_warnings(fms_peg_flight)
  target_link_libraries(fms_peg_flight PUBLIC fms_peg_script fms_host nlohmann_json::nlohmann_json)
endif()
