# fms_estimate: the state and disturbance (wind) estimator between the sensors and the tracker,
# and the offset-free tracker that puts it in front of the NMPC.
add_library(fms_estimate estimator.cpp offset_free.cpp)
fms_warnings(fms_estimate)
# Headers are included as "estimate/estimator.h" from the runtime root.
target_include_directories(fms_estimate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fms_estimate PUBLIC fms_model fms_nmpc)
