# The bytecode format (opcodes.h, bytecode.h), its loader/verifier and disassembler.
add_library(fms_bytecode STATIC bytecode.cpp disasm.cpp)
fms_warnings(fms_bytecode)
fms_headers(fms_bytecode PART bytecode PUBLIC bytecode.h disasm.h opcodes.h)
target_link_libraries(fms_bytecode PUBLIC fms_result nlohmann_json::nlohmann_json PRIVATE fms_io)
