# fms_report: flight recorder, printer, SVG, summary and telemetry, as observers of the host.
add_library(fms_report STATIC recorder.cpp summary.cpp svg.cpp telemetry.cpp)
fms_warnings(fms_report)
fms_headers(fms_report PART report PUBLIC report.h)
target_link_libraries(fms_report PUBLIC fms_host nlohmann_json::nlohmann_json PRIVATE fms_path)
