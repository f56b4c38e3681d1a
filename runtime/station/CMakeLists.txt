# fms_station: the web station of `fms serve --http` (docs/station.md): HTTP and WebSocket from
# civetweb (Debian's libcivetweb-dev; docs/station.md says why not Boost.Beast), the log-in, the
# sessions as parties of the link's command authority, and the page's files (web/, the page
# engineer's) compiled into the library: no JavaScript build step, nothing read from the disk.
# Not find_package(civetweb): Debian's config names the civetweb program (package civetweb),
# which the -dev package does not bring.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY NAMES civetweb REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)

file(GLOB station_web LIST_DIRECTORIES false CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
list(FILTER station_web EXCLUDE REGEX "/\\.[^/]*$")  # no hidden files (.gitignore, editors')
list(JOIN station_web "|" station_web_arg)
set(station_assets ${CMAKE_CURRENT_BINARY_DIR}/station_assets.cpp)
add_custom_command(
  OUTPUT ${station_assets}
  COMMAND ${CMAKE_COMMAND} -DOUT=${station_assets} "-DFILES=${station_web_arg}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${station_web} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the station page's files (runtime/station/web)"
  VERBATIM)

add_library(fms_station STATIC station.cpp protocol.cpp ${station_assets})
fms_warnings(fms_station)
fms_headers(fms_station PART station PUBLIC station.h)
target_include_directories(fms_station SYSTEM PRIVATE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(fms_station PUBLIC fms_link fms_profile nlohmann_json::nlohmann_json
                                  Threads::Threads
                                  PRIVATE fms_console ${CIVETWEB_LIBRARY} OpenSSL::Crypto)
