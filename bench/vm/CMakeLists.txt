# vm_bench: the sequencer's own cost per control tick (Google Benchmark), and the speed of
# `fms fly` on the demo mission with the NMPC in the loop (reads `fms fly --json`).
find_package(benchmark REQUIRED)
add_executable(vm_bench vm_bench.cpp)
fms_warnings(vm_bench)
target_link_libraries(vm_bench PRIVATE fms_vm benchmark::benchmark)
