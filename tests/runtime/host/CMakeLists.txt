fms_add_test(host_test SOURCES host_test.cpp LIBS fms_host)
add_dependencies(host_test vclc)
