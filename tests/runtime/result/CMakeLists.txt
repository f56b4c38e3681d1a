fms_add_test(result_test SOURCES result_test.cpp LIBS fms_result)
