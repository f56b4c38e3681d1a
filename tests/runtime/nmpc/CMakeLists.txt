fms_add_test(nmpc_test SOURCES nmpc_test.cpp LIBS fms_nmpc fms_host fms_sim fms_model)
# No fms_host here: the NMPC binds dmumps_c itself (the host may bind it in its place).
fms_add_test(mumps_analysis_test SOURCES mumps_analysis_test.cpp LIBS fms_nmpc fms_model)
fms_add_test(estimator_test SOURCES estimator_test.cpp LIBS fms_estimate fms_sim)
fms_add_test(offset_free_test SOURCES offset_free_test.cpp LIBS fms_estimate fms_nmpc fms_host fms_report fms_sim)
