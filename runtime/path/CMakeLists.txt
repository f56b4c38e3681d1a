# fms_path: the geometry of a flown path shared by the flight modes and the compiler's envelope
# check (pass-by corners), and the measures of a flown track against its waypoints.
add_library(fms_path STATIC corner.cpp track_metrics.cpp)
fms_warnings(fms_path)
fms_headers(fms_path PART path PUBLIC corner.h track_metrics.h)
target_link_libraries(fms_path PUBLIC fms_profile Eigen3::Eigen)
