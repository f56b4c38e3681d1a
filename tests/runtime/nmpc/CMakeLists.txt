fms_add_test(nmpc_test SOURCES nmpc_test.cpp LIBS fms_nmpc fms_host fms_sim fms_model)
fms_add_test(estimator_test SOURCES estimator_test.cpp LIBS fms_estimate fms_sim)
fms_add_test(offset_free_test SOURCES offset_free_test.cpp LIBS fms_estimate fms_nmpc fms_host fms_report fms_sim)
