// The page's files (runtime/station/web/), compiled into the binary by embed_web.cmake at build
// time: nothing is read from the disk while serving. Private to fms_station.
#pragma once

#include <span>
#include <string_view>

namespace fms::station {

struct Asset {
  std::string_view path;  // "/index.html", "/station.js", ...
  std::string_view type;  // its Content-Type
  std::string_view bytes;
};

// Every file of web/, in name order (station_assets.cpp, generated).
std::span<const Asset> assets();

}  // namespace fms::station
