fms_add_test(nmpc_test SOURCES nmpc_test.cpp LIBS fms_nmpc fms_host fms_sim fms_model)
