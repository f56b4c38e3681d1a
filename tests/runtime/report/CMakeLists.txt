fms_add_test(report_test SOURCES report_test.cpp LIBS fms_report)
# The verdict of a flight against its plan: on hand-made records, and flown with the NMPC.
fms_add_test(report_verdict_test SOURCES verdict_test.cpp LIBS fms_report fms_nmpc fms_estimate)
