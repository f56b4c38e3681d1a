# fms_nmpc: the Ipopt NMPC tracker behind the Tracker interface.
add_library(fms_nmpc nmpc.cpp lqr.cpp)
fms_warnings(fms_nmpc)
fms_headers(fms_nmpc PART nmpc PUBLIC nmpc.h lqr.h)
target_link_libraries(fms_nmpc PUBLIC fms_tracker fms_model PRIVATE PkgConfig::IPOPT)
