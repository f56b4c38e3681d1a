# fms, the vehicle host: main.cpp plus one cmd_<name>.cpp per subcommand in commands.def.
file(GLOB fms_command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
# The console and the server drive the vehicle host: built where it exists.
if(EXISTS ${PROJECT_SOURCE_DIR}/runtime/host/CMakeLists.txt)
  set(fms_have_host ON)
else()
  list(REMOVE_ITEM fms_command_sources ${CMAKE_CURRENT_SOURCE_DIR}/cmd_repl.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/cmd_serve.cpp)
endif()
add_executable(fms main.cpp ${fms_command_sources})
fms_warnings(fms)
if(fms_have_host)
  target_compile_definitions(fms PRIVATE FMS_HAVE_HOST)
  target_link_libraries(fms PRIVATE fms_console fms_link)
endif()
target_include_directories(fms PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Each part's library is linked here, one line per part.
target_link_libraries(fms PRIVATE Threads::Threads nlohmann_json::nlohmann_json fms_host fms_report fms_nmpc fms_sim fms_model fms_script fms_vm fms_vm_dynamic fms_flight vcl_compiler)
