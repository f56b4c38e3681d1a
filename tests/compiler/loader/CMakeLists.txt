# The one mission loader (compiler/loader): what every door loads, fed to the function itself.
fms_add_test(loader_test SOURCES loader_test.cpp diagnostics_test.cpp LIBS vcl_loader fms_io
                                                                    nlohmann_json::nlohmann_json)
add_dependencies(loader_test vclc)
