fms_add_test(profile_test SOURCES profile_test.cpp LIBS fms_profile nlohmann_json::nlohmann_json)
