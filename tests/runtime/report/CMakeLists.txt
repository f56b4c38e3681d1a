fms_add_test(report_test SOURCES report_test.cpp LIBS fms_report)
