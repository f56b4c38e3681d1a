# fms_estimate: the state and disturbance (wind) estimator between the sensors and the tracker,
# and the offset-free tracker that puts it in front of the NMPC.
add_library(fms_estimate estimator.cpp offset_free.cpp)
fms_warnings(fms_estimate)
# Headers are included as "estimate/estimator.h" from the runtime root.
fms_headers(fms_estimate PART estimate PUBLIC estimator.h offset_free.h)
target_link_libraries(fms_estimate PUBLIC fms_model fms_nmpc)
