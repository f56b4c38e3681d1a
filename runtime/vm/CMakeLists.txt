# fms_vm: the sequencer VM (batch and dynamic VCL), its events, status snapshot and failsafes.
add_library(fms_vm STATIC sequencer.cpp events.cpp reference_flight.cpp)
fms_warnings(fms_vm)
fms_headers(fms_vm PART vm PUBLIC sequencer.h events.h reference_flight.h)
# The tracker interface (tracker/tracker.h) for the solve statistics; the VM never calls a tracker.
target_link_libraries(fms_vm PUBLIC fms_flight fms_bytecode fms_profile fms_tracker Threads::Threads)

# Dynamic mode: VCL text compiled against the vehicle's current state, then queued.
add_library(fms_vm_dynamic STATIC dynamic.cpp)
fms_warnings(fms_vm_dynamic)
fms_headers(fms_vm_dynamic PART vm PUBLIC dynamic.h)
target_link_libraries(fms_vm_dynamic PUBLIC fms_vm vcl_compiler)
