# libFuzzer target for the bytecode loader (configure with CC=clang CXX=clang++ -DFMS_FUZZ=ON):
#   cmake --build build-fuzz --target fuzz_load
#   build-fuzz/tests/fuzz/fuzz_load -max_total_time=60 CORPUS_DIR
# The compiler has no libFuzzer target: clang 14 rejects Debian's ANTLR 4.9 runtime headers
# (dfa::Vocabulary's const members make InterpreterData's constructor ill-formed), so nothing
# that includes the generated parser builds with clang. The compiler is fuzzed by the
# deterministic mutation test in tests/compiler/mutation_test.cpp instead. (AFL++'s GCC plugin,
# the other coverage-guided route, is unusable too: Debian 12's afl++ 4.04c plugin refuses the
# updated gcc 12.2.0-14+deb12u1, "GCC and plugin have incompatible versions".)
if(FMS_FUZZ)
  add_executable(fuzz_load fuzz_load.cpp)
  fms_warnings(fuzz_load)
  target_link_options(fuzz_load PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_load PRIVATE fms_bytecode)
endif()
