fms_add_test(mavlink_test SOURCES messages_test.cpp frame_test.cpp door_test.cpp mission_test.cpp
             LIBS fms_mavlink INTERNALS fms_mavlink)
