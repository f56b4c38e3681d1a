fms_add_test(flight_test SOURCES speed_profile_test.cpp modes_test.cpp corner_modes_test.cpp LIBS fms_flight INTERNALS fms_flight)
fms_add_test(path_test SOURCES corner_test.cpp track_metrics_test.cpp LIBS fms_path)
