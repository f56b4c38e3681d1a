fms_add_test(path_test SOURCES corner_test.cpp track_metrics_test.cpp LIBS fms_path)
