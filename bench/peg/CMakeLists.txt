# peg_bench: evader-map updates/s, feature sets/s and Lua decisions/s on 20x20 (docs/peg.md);
# search_bench.sh: the wall time and evals/s of a PEGASUS search on 1 and 2 MPI ranks.
find_package(benchmark REQUIRED)
add_executable(peg_bench peg_bench.cpp)
fms_warnings(peg_bench)
target_link_libraries(peg_bench PRIVATE fms_peg_script benchmark::benchmark)
target_compile_definitions(peg_bench PRIVATE FMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
