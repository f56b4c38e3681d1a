fms_add_test(host_test SOURCES host_test.cpp LIBS fms_host)
add_dependencies(host_test vclc)
# The host's wind and fallback failsafes, flown with the estimator and the NMPC.
fms_add_test(host_wind_test SOURCES wind_test.cpp LIBS fms_host fms_estimate fms_nmpc)
