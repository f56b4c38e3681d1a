# fms_flight: the flight modes. Each turns one VCL instruction into a reference trajectory
# y_d(t) = [x, y, z, psi] and a completion test; none of them knows about the tracker.
add_library(fms_flight STATIC
  speed_profile.cpp leg.cpp mode.cpp
  takeoff_to.cpp hover.cpp fly_to.cpp move_to.cpp bank_to_turn.cpp land.cpp hold.cpp)
fms_warnings(fms_flight)
fms_headers(fms_flight PART flight PUBLIC mode.h)
target_link_libraries(fms_flight PUBLIC fms_bytecode fms_profile fms_path Eigen3::Eigen)
