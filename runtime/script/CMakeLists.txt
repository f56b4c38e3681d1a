# fms_script: the sandboxed Lua host (policies, reward and prior scripts, policy swap).
add_library(fms_script STATIC host.cpp sandbox.cpp bindings.cpp)
fms_warnings(fms_script)
target_include_directories(fms_script PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fms_script PUBLIC fms_peg PkgConfig::LUA Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
