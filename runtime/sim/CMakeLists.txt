# fms_sim: the multi-vehicle simulator with wind, gusts, sensor noise and telemetry.
add_library(fms_sim sim.cpp)
fms_warnings(fms_sim)
target_include_directories(fms_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fms_sim PUBLIC fms_model)
