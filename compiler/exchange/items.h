// Internal: MAVLink mission items as the two file formats carry them.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace fms::exchange::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// MAV_CMD values this code reads or writes by name.
enum Command : int {
  kNavWaypoint = 16,
  kNavLoiterUnlim = 17,
  kNavLoiterTurns = 18,
  kNavLoiterTime = 19,
  kNavReturnToLaunch = 20,
  kNavLand = 21,
  kNavTakeoff = 22,
  kNavDelay = 93,
  kDoJump = 177,
  kDoChangeSpeed = 178,
};

// MAV_FRAME values.
enum Frame : int {
  kFrameGlobal = 0,  // altitude AMSL
  kFrameLocalNed = 1,
  kFrameMission = 2,  // no position: DO_ commands
  kFrameGlobalRelativeAlt = 3,
  kFrameGlobalInt = 5,
  kFrameGlobalRelativeAltInt = 6,
  kFrameGlobalTerrainAlt = 10,
  kFrameGlobalTerrainAltInt = 11,
};

// One mission item: params 1-4, then x = latitude, y = longitude, z = altitude (params 5-7).
// NaN stands for a null / absent value.
struct Item {
  int command = kNavWaypoint;
  int frame = kFrameGlobalRelativeAlt;
  std::array<double, 7> params{0, 0, 0, 0, 0, 0, 0};
  bool autocontinue = true;
  // Where it came from, for diagnostics: the item number (home 0) and the WPL line (0 for .plan).
  int number = 0;
  std::uint32_t line = 0;
  int jump_id = -1;  // .plan doJumpId, -1 when absent
};

// "NAV_WAYPOINT", ... for the commands we know; "" otherwise.
const char* command_name(int command);

// The shortest decimal that reads back as the same double ("nan" for NaN).
std::string shortest(double v);

}  // namespace fms::exchange::detail
