# libFuzzer targets (configure with CC=clang CXX=clang++ -DFMS_FUZZ=ON):
#   cmake --build build-fuzz --target fuzz_load fuzz_compile
#   build-fuzz/tests/fuzz/fuzz_load -max_total_time=60 CORPUS_DIR
#   build-fuzz/tests/fuzz/fuzz_compile -dict=tests/fuzz/vcl.dict -max_total_time=60 CORPUS_DIR missions
# fuzz_load: the bytecode loader on arbitrary bytes. fuzz_compile: the whole compiler (ANTLR
# front end, checks, code generation, verifier) on arbitrary text; seed it with missions/.
# The deterministic mutation test in tests/compiler/mutation_test.cpp keeps a sample of both in
# every test run.
if(FMS_FUZZ)
  add_executable(fuzz_load fuzz_load.cpp)
  fms_warnings(fuzz_load)
  target_link_options(fuzz_load PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_load PRIVATE fms_bytecode)

  add_executable(fuzz_compile fuzz_compile.cpp)
  fms_warnings(fuzz_compile)
  target_link_options(fuzz_compile PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_compile PRIVATE vcl_compiler)
endif()
