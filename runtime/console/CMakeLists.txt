# fms_console: the operator console (REPL, scripts, the command set, the link backend) and,
# where the vehicle host exists, HostService: the command set executed on the host, which
# `fms repl` runs in-process and `fms serve` puts behind the link.
pkg_check_modules(READLINE REQUIRED IMPORTED_TARGET readline)
add_library(fms_console STATIC commands.cpp console.cpp options.cpp repl.cpp remote.cpp)
fms_warnings(fms_console)
fms_headers(fms_console PART console PUBLIC commands.h console.h failsafes.h service.h)
target_link_libraries(fms_console PUBLIC fms_link nlohmann_json::nlohmann_json Threads::Threads
                                  PRIVATE PkgConfig::READLINE CLI11::CLI11 fms_io vcl_compiler)
if(EXISTS ${PROJECT_SOURCE_DIR}/runtime/host/CMakeLists.txt)
  target_sources(fms_console PRIVATE service.cpp game_view.cpp)
  target_link_libraries(fms_console PUBLIC fms_host PRIVATE fms_peg_flight fms_report fms_script vcl_compiler vcl_loader)
  target_compile_definitions(fms_console PRIVATE FMS_LUA_DIR="${PROJECT_SOURCE_DIR}/lua")
endif()
