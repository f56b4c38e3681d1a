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
