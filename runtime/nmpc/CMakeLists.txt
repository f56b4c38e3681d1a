# fms_nmpc: the Ipopt NMPC tracker behind the Tracker interface, and its LQR fallback.
add_library(fms_nmpc nmpc.cpp tracking_nlp.cpp fallback.cpp derivative_checks.cpp lqr.cpp)
fms_warnings(fms_nmpc)
fms_headers(fms_nmpc PART nmpc PUBLIC nmpc.h lqr.h ONLY nmpc.h lqr.h tracking_nlp.h tracker_impl.h)
target_link_libraries(fms_nmpc PUBLIC fms_tracker fms_model PRIVATE PkgConfig::IPOPT)

# fms_estimate: the state and disturbance (wind) estimator between the sensors and the tracker,
# and the offset-free tracker that puts it in front of the NMPC. A library of its own above the
# NMPC, so that the NMPC alone stays usable (and testable) on the true state.
add_library(fms_estimate estimator.cpp offset_free.cpp)
fms_warnings(fms_estimate)
fms_headers(fms_estimate PART nmpc PUBLIC estimator.h offset_free.h ONLY estimator.h offset_free.h)
target_link_libraries(fms_estimate PUBLIC fms_model fms_nmpc)
