# link_bench: command round trip over the authenticated loopback link, and telemetry fan-out.
add_executable(link_bench link_bench.cpp)
fms_warnings(link_bench)
target_link_libraries(link_bench PRIVATE fms_link)
