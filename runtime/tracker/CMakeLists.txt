# fms_tracker: the tracking interface only (tracker.h), shared by the VM, the vehicle host and
# the trackers that implement it (the NMPC; test doubles).
add_library(fms_tracker INTERFACE)
target_include_directories(fms_tracker INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fms_tracker INTERFACE fms_model)
