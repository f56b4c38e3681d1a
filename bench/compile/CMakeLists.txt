# vclc_bench: compiler throughput and peak memory on generated missions (10k, 100k, 1M commands).
add_executable(vclc_bench bench_compile.cpp)
fms_warnings(vclc_bench)
target_link_libraries(vclc_bench PRIVATE vcl_compiler nlohmann_json::nlohmann_json)
