# fms_cli: the tools' command lines (vclc and fms), declared with CLI11: one style of --help, one
# wording and exit status for usage errors, the shared checks of option values, '-' for stdout.
add_library(fms_cli STATIC cli.cpp)
fms_warnings(fms_cli)
fms_headers(fms_cli PART cli PUBLIC cli.h)
target_link_libraries(fms_cli PUBLIC CLI11::CLI11 PRIVATE nlohmann_json::nlohmann_json)
