fms_add_test(report_test SOURCES report_test.cpp LIBS fms_report)
# The verdict of a flight against its plan: on hand-made records, and flown with the NMPC.
fms_add_test(report_verdict_test SOURCES verdict_test.cpp LIBS fms_report fms_nmpc fms_estimate)
# The pictures and exports (SVG, GeoJSON, KML) on hand-made records; the geodetic frame checked
# against mission exchange's.
fms_add_test(report_picture_test SOURCES picture_test.cpp LIBS fms_report vcl_exchange
             INTERNALS fms_report vcl_exchange)
