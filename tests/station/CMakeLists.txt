# The web station (runtime/station, docs/station.md) through a raw HTTP/WebSocket client over
# loopback (ws_client.h), with the real command service and link server behind it. The page's
# browser tests are under browser/.
fms_add_test(station_test SOURCES station_test.cpp
             LIBS fms_station fms_console fms_link fms_host)
# fms serve --http end to end: the URL it prints logs in.
fms_add_test(station_serve_test SOURCES serve_test.cpp LIBS fms_station fms_link)
add_dependencies(station_serve_test fms)
target_compile_definitions(station_serve_test PRIVATE FMS_EXE="$<TARGET_FILE:fms>")
