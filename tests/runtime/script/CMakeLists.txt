fms_add_test(script_test SOURCES host_test.cpp abuse_test.cpp swap_test.cpp LIBS fms_script)
