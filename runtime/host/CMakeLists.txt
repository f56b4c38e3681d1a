# fms_host: the vehicle host, the one closed loop (world, vehicles, pacing, command set,
# observers) that every front end drives.
add_library(fms_host STATIC host.cpp lanes.cpp maneuvers.cpp schedule.cpp solver_guard.cpp)
fms_warnings(fms_host)
fms_headers(fms_host PART host PUBLIC host.h maneuvers.h schedule.h)
target_link_libraries(fms_host PUBLIC fms_result fms_vm fms_vm_dynamic fms_tracker fms_sim vcl_compiler PRIVATE fms_nmpc fms_estimate ${CMAKE_DL_LIBS})
