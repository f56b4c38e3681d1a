# fms_path: the geometry of a flown path shared by the flight modes and the compiler's envelope
# check (pass-by corners), and the measures of a flown track against its waypoints. A library of
# its own, below the modes, so that the compiler and the reports use it without the modes.
add_library(fms_path STATIC corner.cpp track_metrics.cpp)
fms_warnings(fms_path)
fms_headers(fms_path PART flight PUBLIC corner.h track_metrics.h ONLY corner.h track_metrics.h)
target_link_libraries(fms_path PUBLIC fms_profile Eigen3::Eigen)

# fms_flight: the flight modes. Each turns one VCL instruction into a reference trajectory
# y_d(t) = [x, y, z, psi] and a completion test; none of them knows about the tracker.
add_library(fms_flight STATIC
  speed_profile.cpp leg.cpp mode.cpp
  takeoff_to.cpp hover.cpp fly_to.cpp move_to.cpp bank_to_turn.cpp land.cpp hold.cpp)
fms_warnings(fms_flight)
fms_headers(fms_flight PART flight PUBLIC mode.h SKIP "corner\\.h" "track_metrics\\.h")
target_link_libraries(fms_flight PUBLIC fms_bytecode fms_profile fms_path Eigen3::Eigen)
