# script_bench: host overhead per act() call and the cost of the C++ ctx helpers from Lua.
find_package(benchmark REQUIRED)
add_executable(script_bench script_bench.cpp)
fms_warnings(script_bench)
target_link_libraries(script_bench PRIVATE fms_script benchmark::benchmark)
target_compile_definitions(script_bench PRIVATE FMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
