# libFuzzer targets (configure with CC=clang CXX=clang++ -DFMS_FUZZ=ON):
#   cmake --build build-fuzz --target fuzz_load fuzz_compile
#   build-fuzz/tests/fuzz/fuzz_load -max_total_time=60 CORPUS_DIR
#   build-fuzz/tests/fuzz/fuzz_compile -dict=tests/fuzz/vcl.dict -max_total_time=60 CORPUS_DIR missions
#   build-fuzz/tests/fuzz/fuzz_exchange -max_total_time=60 CORPUS_DIR tests/compiler/exchange/files
# fuzz_load: the bytecode loader on arbitrary bytes. fuzz_compile: the whole compiler (ANTLR
# front end, checks, code generation, verifier) on arbitrary text; seed it with missions/.
# fuzz_exchange: .plan / QGC WPL import (and re-export of what it accepts) on arbitrary bytes.
# Without FMS_FUZZ both harnesses are built against replay_test.cpp instead and run on the
# missions (and the bytecode compiled from them) in every test run, so that their oracles
# hold; the mutation test in tests/compiler/mutation_test.cpp adds thousands of mutants.
if(FMS_FUZZ)
  add_executable(fuzz_load fuzz_load.cpp)
  fms_warnings(fuzz_load)
  target_link_options(fuzz_load PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_load PRIVATE fms_bytecode)

  add_executable(fuzz_compile fuzz_compile.cpp)
  fms_warnings(fuzz_compile)
  target_link_options(fuzz_compile PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_compile PRIVATE vcl_compiler)

  add_executable(fuzz_exchange fuzz_exchange.cpp)
  fms_warnings(fuzz_exchange)
  target_link_options(fuzz_exchange PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_exchange PRIVATE vcl_exchange)
else()
  fms_add_test(fuzz_compile_replay SOURCES fuzz_compile.cpp replay_test.cpp LIBS vcl_compiler)
  fms_add_test(fuzz_load_replay SOURCES fuzz_load.cpp replay_test.cpp LIBS vcl_compiler)
  target_compile_definitions(fuzz_load_replay PRIVATE FMS_REPLAY_BYTECODE)
  fms_add_test(fuzz_exchange_replay SOURCES fuzz_exchange.cpp replay_exchange_test.cpp
               LIBS vcl_exchange)
endif()

# fuzz_link_frame: the link's frame parser, the link state and the payload parser on arbitrary
# bytes (docs/link.md); replayed on well-formed frames, their prefixes and mutants otherwise.
#   build-fuzz/tests/fuzz/fuzz_link_frame -max_total_time=60 CORPUS_DIR
if(FMS_FUZZ)
  add_executable(fuzz_link_frame fuzz_link_frame.cpp)
  fms_warnings(fuzz_link_frame)
  target_link_options(fuzz_link_frame PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_link_frame PRIVATE fms_link)
  fms_internals(fuzz_link_frame fms_link)
else()
  fms_add_test(fuzz_link_frame_replay SOURCES fuzz_link_frame.cpp link_replay_test.cpp LIBS fms_link INTERNALS fms_link)
endif()

# fuzz_mavlink_frame: the MAVLink frame parser and message signing on arbitrary bytes
# (docs/mavlink.md), seeded from mavlink_corpus/ (the frames written by hand in the doc's
# "Frames", a signed one, signing-mode inputs); replayed on that corpus, its prefixes and
# mutants otherwise.
#   build-fuzz/tests/fuzz/fuzz_mavlink_frame -max_total_time=60 CORPUS_DIR tests/fuzz/mavlink_corpus
# The fuzz build compiles only the three sources the target reaches (the door and the endpoint
# would pull the console, the host and the compiler into the instrumented build).
if(FMS_FUZZ)
  find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
  add_executable(fuzz_mavlink_frame fuzz_mavlink_frame.cpp
                 ${PROJECT_SOURCE_DIR}/runtime/mavlink/messages.cpp
                 ${PROJECT_SOURCE_DIR}/runtime/mavlink/frame.cpp
                 ${PROJECT_SOURCE_DIR}/runtime/mavlink/signing.cpp)
  fms_warnings(fuzz_mavlink_frame)
  target_link_options(fuzz_mavlink_frame PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_mavlink_frame PRIVATE ${CMAKE_BINARY_DIR}/include/fms_mavlink)
  fms_internals(fuzz_mavlink_frame fms_mavlink)
  target_link_libraries(fuzz_mavlink_frame PRIVATE fms_link fms_result OpenSSL::Crypto)
else()
  fms_add_test(fuzz_mavlink_frame_replay SOURCES fuzz_mavlink_frame.cpp mavlink_replay_test.cpp
               LIBS fms_mavlink)
endif()
