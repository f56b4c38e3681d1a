# Mission exchange: QGroundControl .plan and QGC WPL 110 files in and out (docs/mission-exchange.md).
# GeographicLib's Debian package ships its find module outside CMake's search path, so the
# library is found by name.
find_path(GEOGRAPHICLIB_INCLUDE_DIR GeographicLib/LocalCartesian.hpp REQUIRED)
find_library(GEOGRAPHICLIB_LIBRARY NAMES GeographicLib REQUIRED)

add_library(vcl_exchange STATIC geodetic.cpp export.cpp readers.cpp import.cpp)
fms_warnings(vcl_exchange)
# Headers are included as "exchange/exchange.h".
fms_headers(vcl_exchange PART compiler/exchange PUBLIC exchange.h)
target_include_directories(vcl_exchange SYSTEM PUBLIC ${GEOGRAPHICLIB_INCLUDE_DIR})
target_link_libraries(vcl_exchange PUBLIC vcl_compiler fms_bytecode fms_profile ${GEOGRAPHICLIB_LIBRARY}
                                   PRIVATE nlohmann_json::nlohmann_json)
