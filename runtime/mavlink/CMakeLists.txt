# fms_mavlink: the MAVLink 2 door of `fms serve` (docs/mavlink.md): framing, checksums and the
# few message definitions it speaks (messages.h, written from common.xml), the streaming parser,
# message signing (signing.h, SHA-256 from OpenSSL libcrypto),
# and the UDP/TCP endpoint that puts the command service behind them.
find_path(GEOGRAPHICLIB_INCLUDE_DIR GeographicLib/LocalCartesian.hpp REQUIRED)
find_library(GEOGRAPHICLIB_LIBRARY NAMES GeographicLib REQUIRED)

find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
add_library(fms_mavlink STATIC messages.cpp frame.cpp signing.cpp mission.cpp door.cpp endpoint.cpp)
fms_warnings(fms_mavlink)
fms_headers(fms_mavlink PART mavlink PUBLIC messages.h frame.h signing.h endpoint.h)
target_include_directories(fms_mavlink SYSTEM PRIVATE ${GEOGRAPHICLIB_INCLUDE_DIR})
target_link_libraries(fms_mavlink PUBLIC fms_result fms_link fms_profile nlohmann_json::nlohmann_json
                                  Threads::Threads
                                  PRIVATE fms_console vcl_loader OpenSSL::Crypto ${GEOGRAPHICLIB_LIBRARY})
