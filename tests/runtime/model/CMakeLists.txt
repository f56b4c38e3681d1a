fms_add_test(model_test SOURCES model_test.cpp LIBS fms_model)
