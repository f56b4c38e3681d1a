fms_add_test(vm_test SOURCES sequencer_test.cpp dynamic_test.cpp failsafe_test.cpp
  lookahead_test.cpp reference_flight_test.cpp LIBS fms_vm fms_vm_dynamic)
