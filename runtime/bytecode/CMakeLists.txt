# The bytecode format (opcodes.h, bytecode.h), its loader/verifier and disassembler.
add_library(fms_bytecode STATIC bytecode.cpp disasm.cpp)
fms_warnings(fms_bytecode)
target_include_directories(fms_bytecode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fms_bytecode PUBLIC nlohmann_json::nlohmann_json)
