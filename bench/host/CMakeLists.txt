# host_bench: the vehicle host's own cost per tick and vehicle (Google Benchmark): everything
# but the tracker's solve and the simulator's integration, which are measured apart.
find_package(benchmark REQUIRED)
add_executable(host_bench host_bench.cpp)
fms_warnings(host_bench)
target_include_directories(host_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # the tracker doubles
target_link_libraries(host_bench PRIVATE fms_host fms_report benchmark::benchmark)
