# fms, the vehicle host: main.cpp plus one cmd_<name>.cpp per subcommand in commands.def.
file(GLOB fms_command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(fms main.cpp ${fms_command_sources})
fms_warnings(fms)
fms_headers(fms PART fms)
# Each part's library is linked here, one line per part.
target_link_libraries(fms PRIVATE fms_cli Threads::Threads nlohmann_json::nlohmann_json fms_console fms_link fms_mavlink fms_station fms_estimate fms_host fms_report fms_nmpc fms_sim fms_model fms_peg_flight fms_peg_script fms_script fms_vm fms_vm_dynamic fms_flight vcl_compiler vcl_loader)
target_compile_definitions(fms PRIVATE FMS_LUA_DIR="${PROJECT_SOURCE_DIR}/lua")
