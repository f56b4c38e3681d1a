# fms_nmpc: the Ipopt NMPC tracker behind the Tracker interface, and its LQR fallback.
add_library(fms_nmpc nmpc.cpp tracking_nlp.cpp fallback.cpp derivative_checks.cpp lqr.cpp
                     mumps_analysis.cpp)
fms_warnings(fms_nmpc)
fms_headers(fms_nmpc PART nmpc PUBLIC nmpc.h lqr.h mumps_analysis.h
            ONLY nmpc.h lqr.h mumps_analysis.h tracking_nlp.h tracker_impl.h)
target_link_libraries(fms_nmpc PUBLIC fms_tracker fms_model PRIVATE PkgConfig::IPOPT ${CMAKE_DL_LIBS})
# mumps_analysis.cpp binds dmumps_c for Ipopt; nothing else names it, so every program that links
# the NMPC asks for it (the first archive member defining it is linked: the host's guard, if any).
target_link_options(fms_nmpc INTERFACE "LINKER:--undefined=dmumps_c")

# fms_estimate: the state and disturbance (wind) estimator between the sensors and the tracker,
# and the offset-free tracker that puts it in front of the NMPC. A library of its own above the
# NMPC, so that the NMPC alone stays usable (and testable) on the true state.
add_library(fms_estimate estimator.cpp offset_free.cpp)
fms_warnings(fms_estimate)
fms_headers(fms_estimate PART nmpc PUBLIC estimator.h offset_free.h ONLY estimator.h offset_free.h)
target_link_libraries(fms_estimate PUBLIC fms_model fms_nmpc)
