fms_add_test(host_test SOURCES host_test.cpp LIBS fms_host)
# The host's wind and fallback failsafes, flown with the estimator and the NMPC.
fms_add_test(host_wind_test SOURCES wind_test.cpp LIBS fms_host fms_estimate fms_nmpc)
# Avoidance between vehicles that join at different times, flown with the default tracker.
fms_add_test(host_avoidance_test SOURCES avoidance_test.cpp LIBS fms_host)
# A vehicle standing on the ground keeps its heading and place, flown with the default tracker.
fms_add_test(host_parked_test SOURCES parked_test.cpp LIBS fms_host)
# Two vehicles sent to one spot: a timeout says which vehicle's separation held it off; a
# parked vehicle under a landing one does not fall back. Flown with the default tracker.
fms_add_test(host_separation_test SOURCES separation_test.cpp LIBS fms_host)
# The trackers of a tick on several threads: a seeded crossing flight (default tracker, collision
# term biting) bit-identical on 1, 2 and 3 threads; observers on the control thread in order.
fms_add_test(host_threads_test SOURCES threads_test.cpp LIBS fms_host)
