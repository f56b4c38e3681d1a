# fms_nmpc: the Ipopt NMPC tracker behind the Tracker interface.
add_library(fms_nmpc nmpc.cpp)
fms_warnings(fms_nmpc)
target_include_directories(fms_nmpc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fms_nmpc PUBLIC fms_tracker fms_model PRIVATE PkgConfig::IPOPT)
