fms_add_test(exchange_test
  SOURCES roundtrip_test.cpp plan_schema_test.cpp import_test.cpp geodetic_test.cpp
  LIBS vcl_exchange nlohmann_json::nlohmann_json INTERNALS vcl_exchange)
target_compile_definitions(exchange_test PRIVATE VCLC_PATH="$<TARGET_FILE:vclc>")
add_dependencies(exchange_test vclc)
