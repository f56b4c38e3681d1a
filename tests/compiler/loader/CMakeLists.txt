# The one mission loader (compiler/loader): what every door loads, fed to the function itself.
fms_add_test(loader_test SOURCES loader_test.cpp LIBS vcl_loader)
add_dependencies(loader_test vclc)
