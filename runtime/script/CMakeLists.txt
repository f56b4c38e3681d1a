# fms_script: the sandboxed Lua host (policies, reward and prior scripts, policy swap).
add_library(fms_script STATIC host.cpp sandbox.cpp bindings.cpp)
fms_warnings(fms_script)
fms_headers(fms_script PART script PUBLIC script_host.h)
target_link_libraries(fms_script PUBLIC fms_result fms_peg PkgConfig::LUA Threads::Threads PRIVATE fms_io nlohmann_json::nlohmann_json)
