# Generates the VCL lexer and parser from Vcl.g4 into the build tree and builds them as their
# own library, without our warning flags (the code is not ours).
set(VCL_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(VCL_GEN_SOURCES ${VCL_GEN_DIR}/VclLexer.cpp ${VCL_GEN_DIR}/VclParser.cpp)
set(VCL_GEN_HEADERS ${VCL_GEN_DIR}/VclLexer.h ${VCL_GEN_DIR}/VclParser.h)

add_custom_command(
  OUTPUT ${VCL_GEN_SOURCES} ${VCL_GEN_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VCL_GEN_DIR}
  COMMAND ${ANTLR4_TOOL} -Dlanguage=Cpp -no-listener -no-visitor -package vcl::gen
          -Xexact-output-dir -o ${VCL_GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/Vcl.g4
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Vcl.g4
  COMMENT "antlr4: generating the VCL parser from Vcl.g4"
  VERBATIM)

add_library(vcl_grammar STATIC ${VCL_GEN_SOURCES})
target_include_directories(vcl_grammar SYSTEM PUBLIC ${VCL_GEN_DIR})
target_link_libraries(vcl_grammar PUBLIC antlr4_runtime_sys)
target_compile_options(vcl_grammar PRIVATE -w)
# antlr4 4.7.2 emits u8"" literals as std::string, which C++20 (char8_t) rejects: build as C++17.
set_target_properties(vcl_grammar PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_STANDARD 17)

# The front end overrides ANTLR runtime internals (compiler/frontend/antlr_tuning.h) and reads the
# generated parser's tree by position (compiler/frontend/converter.cpp): both were written against
# the 4.7.2 tool and the 4.9 C++ runtime (Debian 12). Other versions may build and then lex or
# parse wrongly, so they are refused here; compiler/frontend.cpp checks the loaded runtime too.
set(VCL_ANTLR_TOOL_VERSION 4.7.2)
set(VCL_ANTLR_RUNTIME_VERSION 4.9)
if(NOT antlr4-runtime_VERSION MATCHES "^4\\.9(\\.[0-9]+)?$")
  message(FATAL_ERROR
    "the ANTLR C++ runtime found is version '${antlr4-runtime_VERSION}', but the VCL front end "
    "was written against 4.9.x (Debian 12's libantlr4-runtime-dev); install that version, or "
    "review compiler/frontend/antlr_tuning.h and the differential test before changing this pin")
endif()
execute_process(COMMAND ${ANTLR4_TOOL} OUTPUT_VARIABLE vcl_antlr_out ERROR_VARIABLE vcl_antlr_err
                RESULT_VARIABLE vcl_antlr_rc)
string(REGEX MATCH "Version ([0-9][0-9.]*)" vcl_antlr_match "${vcl_antlr_out}${vcl_antlr_err}")
if(NOT CMAKE_MATCH_1 STREQUAL VCL_ANTLR_TOOL_VERSION)
  message(FATAL_ERROR
    "the ANTLR tool ${ANTLR4_TOOL} is version '${CMAKE_MATCH_1}', but the VCL front end was "
    "written against ${VCL_ANTLR_TOOL_VERSION} (Debian 12's antlr4 package); install that version, "
    "or review compiler/frontend/antlr_tuning.h and the differential test before changing this pin")
endif()
message(STATUS "ANTLR tool ${CMAKE_MATCH_1}, C++ runtime ${antlr4-runtime_VERSION}")
target_compile_definitions(vcl_grammar PUBLIC VCL_ANTLR_RUNTIME_VERSION="${VCL_ANTLR_RUNTIME_VERSION}")
