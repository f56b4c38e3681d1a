# fms_tracker: the tracking interface only (tracker.h), shared by the VM, the vehicle host and
# the trackers that implement it (the NMPC; test doubles).
add_library(fms_tracker INTERFACE)
fms_headers(fms_tracker PART tracker PUBLIC tracker.h)
target_link_libraries(fms_tracker INTERFACE fms_model)
