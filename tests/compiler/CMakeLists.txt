fms_add_test(compiler_test
  SOURCES cases_test.cpp golden_test.cpp semantics_test.cpp mutation_test.cpp vclc_cli_test.cpp
          gate_test.cpp cascade_test.cpp
  LIBS vcl_compiler fms_io nlohmann_json::nlohmann_json INTERNALS vcl_compiler)
target_compile_definitions(compiler_test PRIVATE VCLC_PATH="$<TARGET_FILE:vclc>")
add_dependencies(compiler_test vclc)

# The tuned ANTLR lexer/parser against the stock runtime classes (reads the front end's internals).
fms_add_test(compiler_differential_test
  SOURCES differential_test.cpp
  LIBS vcl_compiler vcl_grammar INTERNALS vcl_compiler)
