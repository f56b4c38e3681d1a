# link_bench: command round trip over the authenticated loopback link, telemetry fan-out, and
# the control loop's tick timing while `fms serve`'s service flies a mission; --station: that
# timing with 8 vehicles and 20 web-station pages.
add_executable(link_bench link_bench.cpp)
fms_warnings(link_bench)
target_link_libraries(link_bench PRIVATE fms_link fms_console fms_host fms_station vcl_loader)
# --station's pages: the station tests' raw WebSocket client (tests/station/ws_client.h).
target_include_directories(link_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(link_bench PRIVATE FMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
