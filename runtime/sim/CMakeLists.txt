# fms_sim: the multi-vehicle simulator with wind, gusts, sensor noise and telemetry.
add_library(fms_sim sim.cpp)
fms_warnings(fms_sim)
fms_headers(fms_sim PART sim PUBLIC sim.h)
target_link_libraries(fms_sim PUBLIC fms_model)
