// Import: mission items -> VCL text -> the VCL compiler.
//
// Every position is converted to local NED around the origin and written as an abs coordinate;
// items whose latitude and longitude are 0 (or null) mean "here", the position the vehicle has
// on paper when the item starts. The speed a DO_CHANGE_SPEED sets is written on each FlyTo.
// DO_JUMP loops become repeat blocks with the autopilots' counting: a DO_JUMP counts its
// repeats once per mission, so an inner loop runs its laps on the first pass of an enclosing
// loop and its body once on every later pass (ArduPilot and PX4 reset the counters only when
// the mission restarts). The VCL is compiled like any mission; its diagnostics are reported
// against the items its lines came from.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "compiler/exchange/exchange.h"
#include "compiler/exchange/geodetic.h"
#include "compiler/exchange/items.h"
#include "compiler/exchange/readers.h"

namespace fms::exchange {
namespace {

using compiler::Severity;
using detail::Item;
using detail::kNaN;
using detail::shortest;

constexpr double kSamePlaceM = 0.01;  // Land / RTL closer than this need no flight there
constexpr std::size_t kMaxVclLines = 2'000'000;
constexpr int kMaxLoopDepth = 16;  // VCL's limit on nested repeats

struct Line {
  std::string text;
  int item = -1;  // index into the items, -1 for none
};

// The items as a tree: DO_JUMP loops hold the items they jump back over.
struct Node {
  int item = -1;  // an item, or the DO_JUMP of a loop
  std::vector<Node> body;
  int repeats = 0;  // a loop's DO_JUMP repeat count; the body runs repeats + 1 times
  int first = -1;   // index of the first item this node covers
  bool loop() const { return !body.empty(); }
};

struct Paper {
  double x = 0, y = 0, z = 0;
  double speed = 0;
};

// Coordinates to the micrometre: what the geodetic conversion adds below that is noise.
std::string vcl_metres(double v) {
  const double r = std::round(v * 1e6) / 1e6;
  return shortest(std::fabs(r - v) < 1e-6 ? r : v);
}

// Speeds, durations and headings as the file has them.
std::string vcl_number(double v) {
  return shortest(v);
}

std::string coord(double x, double y, double z) {
  return "(" + vcl_metres(x) + ", " + vcl_metres(y) + ", " + vcl_metres(z) + ")";
}

class Importer {
 public:
  Importer(const std::vector<Item>& items, const ImportOptions& opt, const profile::Home& origin,
           std::vector<Diagnostic>& diags)
      : items_(items), opt_(opt), geo_(origin), diags_(diags) {
    const compiler::StartState& s = opt.compile.start;
    state_.speed = opt.compile.profile.cruise_speed_mps;
    if (s.position_given || s.airborne) {
      state_.x = s.x;
      state_.y = s.y;
      state_.z = s.z;
    }
  }

  bool run(std::vector<Line>& out) {
    std::vector<Node> top;
    if (!build(top)) return false;
    translate(top, true, 0, out);
    return errors_ == 0;
  }

 private:
  // ---- diagnostics (once per item and message, however many laps generate them) -------

  void report(int index, Severity sev, const std::string& message) {
    const Item& it = items_[static_cast<std::size_t>(index)];
    if (!said_.insert({index, message}).second) return;
    if (sev == Severity::kError) ++errors_;
    diags_.push_back({opt_.compile.file_name, it.line, it.number, it.command, sev, message});
  }
  void error(int index, const std::string& m) { report(index, Severity::kError, m); }
  void warning(int index, const std::string& m) { report(index, Severity::kWarning, m); }

  // ---- DO_JUMP structure ---------------------------------------------------------------

  int find_jump_target(int jump_index, double p1) {
    if (!std::isfinite(p1) || p1 != std::floor(p1)) {
      error(jump_index, "param 1 (the item to jump to) must be an item number");
      return -1;
    }
    const int target = static_cast<int>(std::clamp(p1, -1.0, 1e9));
    // .plan files name the target by its doJumpId; WPL files (and plans without ids) by number.
    for (std::size_t i = 0; i < items_.size(); ++i) {
      const Item& it = items_[i];
      if ((it.jump_id >= 0 ? it.jump_id : it.number) == target) return static_cast<int>(i);
    }
    error(jump_index, "jumps to item " + std::to_string(target) + ", which does not exist");
    return -1;
  }

  bool build(std::vector<Node>& top) {
    for (std::size_t i = 0; i < items_.size(); ++i) {
      const int index = static_cast<int>(i);
      const Item& it = items_[i];
      if (it.command != detail::kDoJump) {
        top.push_back({index, {}, 0, index});
        continue;
      }
      const int target = find_jump_target(index, it.params[0]);
      if (target < 0) continue;
      const double r = it.params[1];
      if (target >= index) {
        error(index, "jumps forward or to itself (to item " +
                         std::to_string(items_[static_cast<std::size_t>(target)].number) +
                         "); only loops back are read");
        continue;
      }
      if (!std::isfinite(r) || r != std::floor(r) || r < 0) {
        error(index, r == -1 ? "repeats forever (param 2 = -1): VCL has no endless loop"
                             : "param 2 (the repeat count) must be a whole number >= 0");
        continue;
      }
      if (r + 1 > 1e6) {
        error(index, "repeats " + shortest(r) + " times; VCL repeats at most 1000000 times");
        continue;
      }
      if (r == 0) {
        warning(index, "jumps 0 times: skipped");
        top.push_back({index, {}, 0, index});
        continue;
      }
      // The loop takes the nodes from its target on; the target must start one of them.
      auto k =
          std::find_if(top.begin(), top.end(), [&](const Node& n) { return n.first == target; });
      if (k == top.end()) {
        error(index, "jumps to item " +
                         std::to_string(items_[static_cast<std::size_t>(target)].number) +
                         ", inside an earlier loop: loops must nest");
        continue;
      }
      Node loop{index, {}, static_cast<int>(r), target};
      loop.body.assign(std::make_move_iterator(k), std::make_move_iterator(top.end()));
      top.erase(k, top.end());
      if (depth(loop) > kMaxLoopDepth) {
        error(index, "DO_JUMP loops nest deeper than 16");
        return false;
      }
      top.push_back(std::move(loop));
    }
    return errors_ == 0;
  }

  static int depth(const Node& n) {
    int d = 0;
    for (const Node& c : n.body) d = std::max(d, depth(c));
    return n.loop() ? d + 1 : 0;
  }

  // ---- translation -----------------------------------------------------------------------

  bool emit(std::vector<Line>& out, std::string text, int item, int indent) {
    if (++lines_ > kMaxVclLines) {
      if (!too_long_) error(item, "the mission unrolls into more than 2000000 VCL lines");
      too_long_ = true;
      return false;
    }
    out.push_back({std::string(static_cast<std::size_t>(indent) * 2, ' ') + std::move(text), item});
    return true;
  }

  static bool same_text(const std::vector<Line>& a, const std::vector<Line>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (a[i].text != b[i].text) return false;
    return true;
  }

  // `fresh`: the DO_JUMPs inside still have all their repeats (the first pass of every
  // enclosing loop); otherwise they are spent and their bodies run once.
  void translate(const std::vector<Node>& nodes, bool fresh, int indent, std::vector<Line>& out) {
    for (const Node& n : nodes) {
      if (too_long_) return;
      if (!n.loop()) {
        item(n.item, indent, out);
        continue;
      }
      if (!fresh) {
        translate(n.body, false, indent, out);
        continue;
      }
      // Lap 1 runs inner loops in full, later laps their bodies once. Laps whose text is the
      // same are one repeat block; a lap that differs (a different speed or "here" position,
      // or inner loops) is written on its own.
      std::vector<Line> first, second, third;
      translate(n.body, true, indent + 1, first);
      translate(n.body, false, indent + 1, second);
      if (same_text(first, second)) {
        block(n, n.repeats + 1, first, indent, out);
        continue;
      }
      translate(n.body, false, indent + 1, third);
      if (!same_text(second, third)) {
        error(n.item, "the loop's laps do not settle into one pattern; cannot write it as VCL");
        return;
      }
      unindent(first);
      out.insert(out.end(), first.begin(), first.end());
      if (n.repeats == 1) {
        unindent(second);
        out.insert(out.end(), second.begin(), second.end());
      } else {
        block(n, n.repeats, second, indent, out);
      }
    }
  }

  static void unindent(std::vector<Line>& lines) {
    for (Line& l : lines) l.text.erase(0, std::min<std::size_t>(2, l.text.size()));
  }

  void block(const Node& n, int laps, std::vector<Line>& body, int indent, std::vector<Line>& out) {
    emit(out, "repeat " + std::to_string(laps) + " {" + comment(n.item), n.item, indent);
    out.insert(out.end(), body.begin(), body.end());
    emit(out, "}", n.item, indent);
  }

  std::string comment(int index) const {
    const Item& it = items_[static_cast<std::size_t>(index)];
    const char* name = detail::command_name(it.command);
    return "  # item " + std::to_string(it.number) + ": " + (*name ? name : "command") + " (" +
           std::to_string(it.command) + ")";
  }

  // The item's position as local NED; "here" items take the vehicle's x and y.
  bool position(int index, double& x, double& y, double& z, bool need_altitude = true) {
    const Item& it = items_[static_cast<std::size_t>(index)];
    const double lat = it.params[4], lon = it.params[5], alt = it.params[6];
    switch (it.frame) {
      case detail::kFrameGlobal:
      case detail::kFrameGlobalInt:
      case detail::kFrameGlobalRelativeAlt:
      case detail::kFrameGlobalRelativeAltInt:
        break;
      case detail::kFrameGlobalTerrainAlt:
      case detail::kFrameGlobalTerrainAltInt:
        error(index, "frame " + std::to_string(it.frame) +
                         " (altitude above terrain) needs a terrain model; use frame 0, 3 or 6");
        return false;
      default:
        error(index, "frame " + std::to_string(it.frame) +
                         " is not a global frame; positions are read in frames 0, 3 and 6");
        return false;
    }
    const bool here = std::isnan(lat) || std::isnan(lon) || (lat == 0 && lon == 0);
    if (here) {
      x = state_.x;
      y = state_.y;
    } else {
      if (std::fabs(lat) > 90 || std::fabs(lon) > 180) {
        error(index, "latitude " + shortest(lat) + ", longitude " + shortest(lon) +
                         " is not a position on the Earth");
        return false;
      }
      geo_.to_local(lat, lon, x, y);
      if (std::fabs(x) > bytecode::kMaxCoordinateM || std::fabs(y) > bytecode::kMaxCoordinateM) {
        error(index, "the position is " + shortest(std::round(std::hypot(x, y) / 1000)) +
                         " km from home; missions reach at most 1000 km");
        return false;
      }
    }
    z = state_.z;
    if (need_altitude) {
      if (std::isnan(alt)) {
        error(index, "param 7 (the altitude) is missing");
        return false;
      }
      const bool amsl = it.frame == detail::kFrameGlobal || it.frame == detail::kFrameGlobalInt;
      z = -(amsl ? alt - geo_.home().alt_m : alt);
      if (z == 0) z = 0;
    }
    return true;
  }

  static std::string heading_option(double deg) {
    return std::isfinite(deg) ? " heading=" + vcl_number(deg) + " deg" : "";
  }

  std::string vel() const { return " vel " + vcl_number(state_.speed) + " mps"; }

  void fly_to_and_land(int index, double x, double y, int indent, std::vector<Line>& out) {
    if (std::hypot(x - state_.x, y - state_.y) > kSamePlaceM)
      emit(out, "FlyTo " + coord(x, y, state_.z) + " abs" + vel() + " stopover" + comment(index),
           index, indent);
    emit(out, "Land" + comment(index), index, indent);
    state_ = {x, y, 0, state_.speed};
  }

  void item(int index, int indent, std::vector<Line>& out) {
    const Item& it = items_[static_cast<std::size_t>(index)];
    const auto& p = it.params;
    const auto& profile = opt_.compile.profile;
    if (!it.autocontinue && it.command != detail::kDoJump)
      warning(index, "autoContinue is false: the mission goes on without waiting here");
    double x = 0, y = 0, z = 0;
    switch (it.command) {
      case detail::kNavTakeoff:
        if (!position(index, x, y, z)) return;
        if (std::isfinite(p[3]) && p[3] != 0)
          warning(index, "the takeoff yaw (param 4) is ignored: TakeoffTo keeps the heading");
        emit(out, "TakeoffTo " + coord(x, y, z) + " abs" + comment(index), index, indent);
        state_ = {x, y, z, state_.speed};
        return;
      case detail::kNavWaypoint: {
        if (!position(index, x, y, z)) return;
        const bool hold = std::isfinite(p[0]) && p[0] > 0;
        const bool passby = !hold && std::isfinite(p[2]) && p[2] != 0;
        emit(out,
             "FlyTo " + coord(x, y, z) + " abs" + vel() + (passby ? " passby" : " stopover") +
                 heading_option(p[3]) + comment(index),
             index, indent);
        if (hold)  // the hold time: a stop-over, then a hover for that long
          emit(out,
               "Hover " + coord(x, y, z) + " abs" + heading_option(p[3]) + " " + vcl_number(p[0]) +
                   " sec" + comment(index),
               index, indent);
        state_ = {x, y, z, state_.speed};
        return;
      }
      case detail::kNavLoiterTime:
        if (!position(index, x, y, z)) return;
        if (!std::isfinite(p[0])) {
          error(index, "param 1 (the loiter time, s) is missing");
          return;
        }
        if (std::isfinite(p[2]) && p[2] != 0)
          warning(index,
                  "the loiter radius (param 3) is ignored: the helicopter hovers on the point");
        emit(out,
             "Hover " + coord(x, y, z) + " abs" + heading_option(p[3]) + " " + vcl_number(p[0]) +
                 " sec" + comment(index),
             index, indent);
        state_ = {x, y, z, state_.speed};
        return;
      case detail::kNavLand:
        if (!position(index, x, y, z, false)) return;
        fly_to_and_land(index, x, y, indent, out);
        return;
      case detail::kNavReturnToLaunch:
        fly_to_and_land(index, 0, 0, indent, out);
        return;
      case detail::kNavDelay:
        if (!std::isfinite(p[0]) || p[0] < 0) {
          warning(index, "a delay until a time of day has no VCL counterpart: skipped");
          return;
        }
        if (p[0] > 0)
          emit(out,
               "Hover " + coord(state_.x, state_.y, state_.z) + " abs " + vcl_number(p[0]) +
                   " sec" + comment(index),
               index, indent);
        return;
      case detail::kDoChangeSpeed: {
        const double type = std::isfinite(p[0]) ? p[0] : 1;
        if (type == 2 || type == 3) {
          warning(index,
                  "a climb or descent speed has no VCL counterpart (the profile's rates "
                  "apply): skipped");
          return;
        }
        if (type != 0 && type != 1) {
          error(index, "param 1 (speed type) must be 0 (airspeed) or 1 (ground speed)");
          return;
        }
        if (std::isnan(p[1]) || p[1] == -1) return;  // "no change"
        double v = p[1] == -2 ? profile.cruise_speed_mps : p[1];
        if (p[1] != -2 && std::isfinite(p[3]) && p[3] == 1) v += state_.speed;  // relative
        if (!(v > 0)) {
          error(index, "the speed must be positive, got " + shortest(v) + " m/s");
          return;
        }
        if (v > profile.max_speed_mps + 1e-9) {
          error(index, "speed " + shortest(v) + " m/s exceeds the vehicle's maximum speed of " +
                           shortest(profile.max_speed_mps) + " m/s");
          return;
        }
        state_.speed = v;
        return;
      }
      case detail::kDoJump:
        return;  // a DO_JUMP skipped for 0 repeats (reported in build)
      default: {
        const char* name = detail::command_name(it.command);
        warning(index,
                std::string(*name ? name : "this command") + " has no VCL counterpart: skipped");
        return;
      }
    }
  }

  const std::vector<Item>& items_;
  const ImportOptions& opt_;
  GeodeticFrame geo_;
  std::vector<Diagnostic>& diags_;
  Paper state_;
  std::set<std::pair<int, std::string>> said_;
  std::size_t errors_ = 0;
  std::size_t lines_ = 0;
  bool too_long_ = false;
};

std::string format_home(const profile::Home& h) {
  return shortest(h.lat_deg) + ", " + shortest(h.lon_deg) + ", " + shortest(h.alt_m) + " m AMSL";
}

}  // namespace

std::size_t ImportResult::error_count() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kError; }));
}

std::size_t ImportResult::warning_count() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kWarning; }));
}

compiler::Diagnostic to_compiler(const Diagnostic& d) {
  compiler::Diagnostic out{d.file, d.line, 0, d.severity, d.message};
  out.item = d.item;
  out.command = d.command;
  return out;
}

std::string format_diagnostic(const Diagnostic& d) {
  std::string out = d.file;
  if (d.line > 0) out += ":" + std::to_string(d.line);
  out += ": ";
  if (d.item >= 0) {
    out += "item " + std::to_string(d.item);
    if (d.command >= 0) out += " (command " + std::to_string(d.command) + ")";
    out += ": ";
  }
  return out + compiler::severity_name(d.severity) + ": " + d.message;
}

ImportResult import_mission(std::string_view text, const ImportOptions& options) {
  ImportResult result;
  const std::string& file = options.compile.file_name;
  const Format format = detect_format(file, text);
  if (format == Format::kVcl) {
    result.diagnostics.push_back(
        {file, 0, -1, -1, Severity::kError, "neither a .plan file nor a QGC WPL 110 file"});
    return result;
  }
  detail::ReadResult read =
      format == Format::kPlan ? detail::read_plan(text, file) : detail::read_wpl(text, file);
  result.diagnostics = std::move(read.diagnostics);
  if (!read.ok) return result;
  result.origin = options.home ? *options.home
                  : read.home  ? *read.home
                               : options.compile.profile.home;

  // The plan's fence is not imported; say so unless it is the profile's own box (as we write it).
  if (read.fence_other || !read.fence_polygons.empty()) {
    const GeodeticFrame geo(result.origin);
    const auto& g = options.compile.profile.geofence;
    bool own =
        !read.fence_other && read.fence_polygons.size() == 1 && read.fence_polygons[0].size() == 4;
    const double corners[4][2] = {{g.x_max_m, g.y_min_m},
                                  {g.x_max_m, g.y_max_m},
                                  {g.x_min_m, g.y_max_m},
                                  {g.x_min_m, g.y_min_m}};
    for (std::size_t k = 0; own && k < 4; ++k) {
      double x = 0, y = 0;
      geo.to_local(read.fence_polygons[0][k].first, read.fence_polygons[0][k].second, x, y);
      own = std::hypot(x - corners[k][0], y - corners[k][1]) < 1e-3;
    }
    if (!own)
      result.diagnostics.push_back(
          {file, 0, -1, -1, Severity::kWarning,
           "the plan's geofence is not imported: the vehicle profile's geofence box applies"});
  }
  if (read.rally_points)
    result.diagnostics.push_back({file, 0, -1, -1, Severity::kWarning,
                                  "the plan's rally points are not imported: VCL has none"});

  std::vector<Line> lines;
  const char* origin_from =
      options.home ? "--home"
      : read.home
          ? (format == Format::kPlan ? "the plan's plannedHomePosition" : "the file's home, item 0")
          : "the vehicle profile's home";
  lines.push_back({"# Imported from " + file + " (" +
                       (format == Format::kPlan ? "QGroundControl plan" : "QGC WPL 110") + ", " +
                       std::to_string(read.items.size()) + " items) by vclc",
                   -1});
  lines.push_back({"# Local NED metres (x north, y east, z down) around " +
                       format_home(result.origin) + ", from " + origin_from,
                   -1});
  Importer importer(read.items, options, result.origin, result.diagnostics);
  const bool translated = importer.run(lines);
  for (const Line& l : lines) {
    result.vcl += l.text;
    result.vcl += '\n';
  }
  if (!translated) {
    result.vcl.clear();
    return result;
  }

  // Compile the VCL; each of its diagnostics belongs to the item its line came from.
  compiler::CompileResult compiled = compiler::compile(result.vcl, options.compile);
  for (const compiler::Diagnostic& d : compiled.diagnostics) {
    Diagnostic out{file, 0, -1, -1, d.severity, d.message};
    if (d.line >= 1 && d.line <= lines.size() && lines[d.line - 1].item >= 0) {
      const Item& it = read.items[static_cast<std::size_t>(lines[d.line - 1].item)];
      out.line = it.line;
      out.item = it.number;
      out.command = it.command;
    }
    // One item may become several commands (a waypoint and its hold): the same finding on each
    // is one mistake, said once.
    const bool again = !result.diagnostics.empty() && out.item >= 0 &&
                       result.diagnostics.back().item == out.item &&
                       result.diagnostics.back().message == out.message;
    if (again) continue;
    result.diagnostics.push_back(std::move(out));
  }
  std::stable_sort(result.diagnostics.begin(), result.diagnostics.end(),
                   [](const Diagnostic& a, const Diagnostic& b) { return a.item < b.item; });
  result.ok = compiled.ok && result.error_count() == 0;
  if (result.ok) {
    result.program = std::move(compiled.program);
    // The line table names the mission item each instruction came from, not the generated
    // VCL's line (compiler::numbers_items: the program's source name is the imported file's).
    // A line of no item of its own (none is expected) keeps the item before it: the line table
    // holds no 0.
    std::uint32_t item = 1;
    for (bytecode::Instruction& ins : result.program.code) {
      const int index = ins.line >= 1 && ins.line <= lines.size() ? lines[ins.line - 1].item : -1;
      const int number = index >= 0 ? read.items[static_cast<std::size_t>(index)].number : -1;
      if (number >= 1) item = static_cast<std::uint32_t>(number);
      ins.line = item;
    }
  }
  return result;
}

}  // namespace fms::exchange
