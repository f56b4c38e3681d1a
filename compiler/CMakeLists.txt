# The VCL compiler library (front end, checks, codegen) and the vclc tool.
add_library(vcl_compiler STATIC
  frontend.cpp frontend/keywords.cpp frontend/prescan.cpp frontend/syntax_errors.cpp
  frontend/converter.cpp compiler.cpp diagnostics_json.cpp lower.cpp envelope.cpp gate.cpp
  reference_check.cpp)
fms_warnings(vcl_compiler)
fms_headers(vcl_compiler PART compiler PUBLIC compiler.h diagnostics_json.h SKIP exchange/ loader/)
# fms_vm for the reference flight (reference_check.cpp): the path the flight modes plan.
target_link_libraries(vcl_compiler PUBLIC fms_bytecode fms_profile PRIVATE fms_vm fms_path vcl_grammar Threads::Threads)

add_subdirectory(exchange)
add_subdirectory(loader)

add_executable(vclc vclc.cpp)
fms_warnings(vclc)
target_link_libraries(vclc PRIVATE fms_cli fms_io vcl_compiler vcl_exchange vcl_loader nlohmann_json::nlohmann_json)
