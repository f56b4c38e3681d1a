# fms_report: flight recorder, printer, SVG, GeoJSON/KML, summary and telemetry, as observers of
# the host. vcl_exchange: where an imported mission's items and origin are.
add_library(fms_report STATIC flight_report.cpp geojson.cpp mission_source.cpp recorder.cpp summary.cpp svg.cpp svg_draw.cpp
                              telemetry.cpp)
fms_warnings(fms_report)
fms_headers(fms_report PART report PUBLIC report.h svg_draw.h)
target_link_libraries(fms_report PUBLIC fms_host fms_result nlohmann_json::nlohmann_json PRIVATE fms_io fms_path vcl_exchange)
