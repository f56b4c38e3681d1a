fms_add_test(sim_test SOURCES sim_test.cpp LIBS fms_sim nlohmann_json::nlohmann_json)
