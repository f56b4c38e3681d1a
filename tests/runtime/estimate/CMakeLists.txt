fms_add_test(estimator_test SOURCES estimator_test.cpp LIBS fms_estimate fms_sim)
