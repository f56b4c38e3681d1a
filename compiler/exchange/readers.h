// Internal: the two file readers. They check the file's shape and every value's type and range
// and hand back plain items; what the items mean is import.cpp's business.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include "compiler/exchange/exchange.h"
#include "compiler/exchange/items.h"

namespace fms::exchange::detail {

struct ReadResult {
  bool ok = false;
  std::vector<Item> items;            // numbered from 1 (home is 0)
  std::optional<profile::Home> home;  // the file's own home, when it has a usable one
  // The .plan's geofence, when it has one: its inclusion polygons' vertices (lat, lon), and
  // whether it holds anything else (exclusion polygons, circles).
  std::vector<std::vector<std::pair<double, double>>> fence_polygons;
  bool fence_other = false;
  bool rally_points = false;
  std::vector<Diagnostic> diagnostics;
};

ReadResult read_plan(std::string_view text, const std::string& file);
ReadResult read_wpl(std::string_view text, const std::string& file);

}  // namespace fms::exchange::detail
