fms_add_test(link_test SOURCES frame_test.cpp server_test.cpp authority_test.cpp LIBS fms_link INTERNALS fms_link)
