# estimate_bench: the per-control-step cost of the state/disturbance estimator and of the LQR
# fallback (Google Benchmark); issue 15's target is under 0.5 ms for the two together.
find_package(benchmark REQUIRED)
add_executable(estimate_bench estimate_bench.cpp)
fms_warnings(estimate_bench)
target_link_libraries(estimate_bench PRIVATE fms_estimate fms_nmpc benchmark::benchmark)
