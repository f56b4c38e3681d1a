// The .plan and QGC WPL readers. They trust nothing: sizes, nesting, types and ranges are
// checked before a value is used, and every complaint names the file and the item (or line).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "compiler/exchange/readers.h"

namespace fms::exchange::detail {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxFileBytes = 64u << 20;
constexpr int kMaxJsonDepth = 32;
constexpr std::size_t kMaxLineBytes = 4096;

class Reader {
 public:
  explicit Reader(const std::string& file) : file_(file) {}

  void error(std::string message, int item = -1, int command = -1, std::uint32_t line = 0) {
    result_.diagnostics.push_back(
        {file_, line, item, command, compiler::Severity::kError, std::move(message)});
  }
  void warning(std::string message, int item = -1, int command = -1, std::uint32_t line = 0) {
    result_.diagnostics.push_back(
        {file_, line, item, command, compiler::Severity::kWarning, std::move(message)});
  }
  bool failed() const {
    return std::any_of(
        result_.diagnostics.begin(), result_.diagnostics.end(),
        [](const Diagnostic& d) { return d.severity == compiler::Severity::kError; });
  }
  ReadResult finish() {
    result_.ok = !failed();
    if (!result_.ok) result_.items.clear();
    return std::move(result_);
  }

  // A usable home: finite, in range, and not the 0/0 that tools write when they have none.
  void set_home(double lat, double lon, double alt) {
    if (!std::isfinite(lat) || !std::isfinite(lon) || !std::isfinite(alt)) return;
    if (std::fabs(lat) > 90 || std::fabs(lon) > 180 || (lat == 0 && lon == 0)) return;
    result_.home = profile::Home{lat, lon, alt};
  }

  ReadResult result_;
  std::string file_;
};

// ---- .plan ----------------------------------------------------------------------------------

struct TooDeep : std::runtime_error {
  TooDeep() : std::runtime_error("too deep") {}
};

std::string type_name(const json& j) {
  return j.type_name();
}

bool integer_value(const json& j, double lo, double hi, int& out) {
  if (!j.is_number()) return false;
  const double v = j.get<double>();
  if (!std::isfinite(v) || v != std::floor(v) || v < lo || v > hi) return false;
  out = static_cast<int>(v);
  return true;
}

class PlanReader : public Reader {
 public:
  using Reader::Reader;

  ReadResult read(std::string_view text) {
    if (text.size() > kMaxFileBytes) {
      error("the file is larger than 64 MiB");
      return finish();
    }
    json root;
    try {
      root = json::parse(text.begin(), text.end(), [](int depth, json::parse_event_t, json&) {
        if (depth > kMaxJsonDepth) throw TooDeep();
        return true;
      });
    } catch (const TooDeep&) {
      error("the JSON nests deeper than 32 levels; not a plan");
      return finish();
    } catch (const json::parse_error& e) {
      const std::size_t at = std::min<std::size_t>(e.byte, text.size());
      const std::size_t upto = at ? at - 1 : 0;
      const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(upto), '\n');
      error("invalid JSON at line " + std::to_string(line) + " (byte " + std::to_string(at) + ")");
      return finish();
    }
    if (!root.is_object())
      return fail_file("a .plan file is a JSON object, not " + type_name(root));
    const json* file_type = find(root, "fileType");
    if (!file_type || !file_type->is_string() || file_type->get<std::string>() != "Plan")
      return fail_file("'fileType' must be \"Plan\"");
    int version = 0;
    const json* v = find(root, "version");
    if (!v || !integer_value(*v, 0, 1e6, version) || version != 1)
      return fail_file("'version' must be 1 (the .plan format QGroundControl writes)");
    const json* mission = find(root, "mission");
    if (!mission || !mission->is_object()) return fail_file("'mission' must be an object");
    const json* mv = find(*mission, "version");
    if (!mv || !integer_value(*mv, 0, 1e6, version) || version != 2)
      return fail_file("'mission.version' must be 2");
    if (const json* home = find(*mission, "plannedHomePosition")) {
      if (!home->is_array() || home->size() != 3 ||
          !std::all_of(home->begin(), home->end(), [](const json& x) { return x.is_number(); })) {
        return fail_file("'mission.plannedHomePosition' must be [latitude, longitude, altitude]");
      }
      set_home((*home)[0].get<double>(), (*home)[1].get<double>(), (*home)[2].get<double>());
    }
    const json* items = find(*mission, "items");
    if (!items || !items->is_array()) return fail_file("'mission.items' must be an array");
    for (std::size_t k = 0; k < items->size(); ++k) {
      if (result_.items.size() >= kMaxItems) {
        error("more than 65535 mission items");
        break;
      }
      top_item((*items)[k], k);
    }
    geofence(root);
    if (const json* rally = find(root, "rallyPoints")) {
      const json* points = rally->is_object() ? find(*rally, "points") : nullptr;
      if (!points || !points->is_array()) {
        error("'rallyPoints.points' must be an array");
      } else {
        result_.rally_points = !points->empty();
      }
    }
    return finish();
  }

 private:
  static const json* find(const json& obj, const char* key) {
    auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }

  ReadResult fail_file(std::string why) {
    error(std::move(why));
    return finish();
  }

  // What the geofence holds; import.cpp compares it with the profile's box.
  void geofence(const json& root) {
    const json* fence = find(root, "geoFence");
    if (!fence) return;
    const json* polygons = fence->is_object() ? find(*fence, "polygons") : nullptr;
    const json* circles = fence->is_object() ? find(*fence, "circles") : nullptr;
    if ((polygons && !polygons->is_array()) || (circles && !circles->is_array())) {
      error("'geoFence.polygons' and 'geoFence.circles' must be arrays");
      return;
    }
    result_.fence_other = circles && !circles->empty();
    if (!polygons) return;
    for (const json& poly : *polygons) {
      const json* inclusion = poly.is_object() ? find(poly, "inclusion") : nullptr;
      const json* vertices = poly.is_object() ? find(poly, "polygon") : nullptr;
      if (!vertices || !vertices->is_array() || (inclusion && !inclusion->is_boolean())) {
        error("a 'geoFence.polygons' entry must have a 'polygon' array");
        return;
      }
      if (inclusion && !inclusion->get<bool>()) {
        result_.fence_other = true;
        continue;
      }
      std::vector<std::pair<double, double>> pts;
      for (const json& v : *vertices) {
        if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) {
          error("a geofence vertex must be [latitude, longitude]");
          return;
        }
        pts.push_back({v[0].get<double>(), v[1].get<double>()});
      }
      result_.fence_polygons.push_back(std::move(pts));
    }
  }

  void top_item(const json& j, std::size_t index) {
    const int number = static_cast<int>(result_.items.size() + 1);
    const std::string where = "mission.items[" + std::to_string(index) + "]";
    if (!j.is_object()) {
      error(where + " must be an object, not " + type_name(j), number);
      return;
    }
    const json* type = find(j, "type");
    if (!type || !type->is_string()) {
      error(where + " has no 'type' (SimpleItem or ComplexItem)", number);
      return;
    }
    const std::string t = type->get<std::string>();
    if (t == "SimpleItem") {
      simple_item(j, where);
      return;
    }
    if (t == "ComplexItem") {
      // A survey or corridor scan carries the simple items QGroundControl generated for it.
      const json* tsc = find(j, "TransectStyleComplexItem");
      const json* sub = tsc && tsc->is_object() ? find(*tsc, "Items") : nullptr;
      const json* kind = find(j, "complexItemType");
      const std::string name = kind && kind->is_string() ? kind->get<std::string>() : "?";
      if (!sub || !sub->is_array()) {
        error(where + ": the complex item '" + name +
                  "' carries no TransectStyleComplexItem.Items to import; convert it to simple "
                  "items in QGroundControl",
              number);
        return;
      }
      for (std::size_t k = 0; k < sub->size(); ++k) {
        if (result_.items.size() >= kMaxItems) return;
        const json& s = (*sub)[k];
        const std::string sw = where + ".TransectStyleComplexItem.Items[" + std::to_string(k) + "]";
        if (!s.is_object()) {
          error(sw + " must be an object", static_cast<int>(result_.items.size() + 1));
          continue;
        }
        simple_item(s, sw);
      }
      return;
    }
    error(where + ": unknown item type '" + t + "' (SimpleItem or ComplexItem)", number);
  }

  void simple_item(const json& j, const std::string& where) {
    Item it;
    it.number = static_cast<int>(result_.items.size() + 1);
    // Take the place in the numbering even when broken, so later items keep their numbers.
    result_.items.push_back(it);
    Item& out = result_.items.back();
    const json* cmd = find(j, "command");
    if (!cmd || !integer_value(*cmd, 0, 65535, out.command)) {
      error(where + ": 'command' must be an integer MAV_CMD", out.number);
      out.command = -1;
      return;
    }
    auto bad = [&](const std::string& why) { error(why, out.number, out.command); };
    const json* frame = find(j, "frame");
    if (!frame || !integer_value(*frame, 0, 255, out.frame))
      return bad("'frame' must be an integer MAV_FRAME");
    const json* ac = find(j, "autoContinue");
    if (!ac || !ac->is_boolean()) return bad("'autoContinue' must be true or false");
    out.autocontinue = ac->get<bool>();
    if (const json* id = find(j, "doJumpId")) {
      if (!integer_value(*id, 0, 1e9, out.jump_id)) return bad("'doJumpId' must be an integer");
    }
    const json* params = find(j, "params");
    if (!params || !params->is_array()) return bad("'params' must be an array");
    const json* coordinate = find(j, "coordinate");
    // The two layouts: 7 params with the position in 5-7, or 4 params and a coordinate array.
    const bool old_layout = coordinate != nullptr;
    if (old_layout ? params->size() != 4 : params->size() != 7)
      return bad(old_layout
                     ? "'params' must hold 4 values when a 'coordinate' array is given, not " +
                           std::to_string(params->size())
                     : "'params' must hold 7 values (or 4 and a 'coordinate' array), not " +
                           std::to_string(params->size()));
    auto value = [&](const json& x, const std::string& name, double& v) {
      if (x.is_null()) {
        v = kNaN;  // null stands for NaN, as QGroundControl writes it
        return true;
      }
      if (!x.is_number()) {
        bad(name + " must be a number or null, not " + type_name(x));
        return false;
      }
      v = x.get<double>();
      return true;
    };
    for (std::size_t k = 0; k < params->size(); ++k)
      if (!value((*params)[k], "param " + std::to_string(k + 1), out.params[k])) return;
    if (old_layout) {
      if (!coordinate->is_array() || coordinate->size() != 3)
        return bad("'coordinate' must be [latitude, longitude, altitude]");
      for (std::size_t k = 0; k < 3; ++k)
        if (!value((*coordinate)[k], "coordinate[" + std::to_string(k) + "]", out.params[4 + k]))
          return;
    }
  }
};

// ---- QGC WPL 110 ----------------------------------------------------------------------------

bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && !std::isinf(v);
}

bool parse_int(std::string_view s, long lo, long hi, int& v) {
  long x = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), x);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || x < lo || x > hi) return false;
  v = static_cast<int>(x);
  return true;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  // Tabs are the format; some tools write spaces. Any run of blanks separates two fields.
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == '\t' || line[i] == ' ')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != '\t' && line[j] != ' ') ++j;
    out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

class WplReader : public Reader {
 public:
  using Reader::Reader;

  ReadResult read(std::string_view text) {
    if (text.size() > kMaxFileBytes) {
      error("the file is larger than 64 MiB");
      return finish();
    }
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
    std::uint32_t line_no = 0;
    bool header = false, home = false;
    int expected = 0;
    std::size_t pos = 0;
    while (pos <= text.size()) {
      std::size_t nl = text.find('\n', pos);
      if (nl == std::string_view::npos) nl = text.size();
      std::string_view line = text.substr(pos, nl - pos);
      pos = nl + 1;
      ++line_no;
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
        line.remove_suffix(1);
      if (line.size() > kMaxLineBytes) {
        error("the line is longer than 4096 bytes", -1, -1, line_no);
        break;
      }
      if (!header) {
        header = true;
        if (line.substr(0, 8) != "QGC WPL ") {
          error("not a QGC WPL file: the first line must be 'QGC WPL 110'", -1, -1, line_no);
          break;
        }
        if (line != "QGC WPL 110") {
          error("'" + std::string(line) + "': only version 110 of QGC WPL is read", -1, -1,
                line_no);
          break;
        }
        continue;
      }
      if (line.empty()) continue;
      if (expected > static_cast<int>(kMaxItems)) {
        error("more than 65535 mission items", -1, -1, line_no);
        break;
      }
      if (!item_line(line, line_no, expected)) break;
      if (expected == 0) home = true;
      ++expected;
    }
    if (!header) error("the file is empty; a QGC WPL file starts with 'QGC WPL 110'");
    if (header && !home && !failed())
      error("no home position (item 0) after the header", -1, -1, 2);
    return finish();
  }

 private:
  // One "INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE" line. Returns false
  // when the line is too broken to go on (the numbering is then lost).
  bool item_line(std::string_view line, std::uint32_t line_no, int expected) {
    const auto f = split_fields(line);
    if (f.size() != 12) {
      error(
          "expected 12 tab-separated fields (INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 X Y Z "
          "AUTOCONTINUE), found " +
              std::to_string(f.size()),
          expected, -1, line_no);
      return false;
    }
    int index = 0, current = 0, autocontinue = 0;
    Item it;
    it.line = line_no;
    it.number = expected;
    if (!parse_int(f[0], 0, 1 << 20, index) || index != expected) {
      error("the item number is '" + std::string(f[0]) + "', expected " + std::to_string(expected) +
                " (items count up from 0, the home)",
            expected, -1, line_no);
      return false;
    }
    if (!parse_int(f[3], 0, 65535, it.command)) {
      error("the command '" + std::string(f[3]) + "' is not a MAV_CMD number", expected, -1,
            line_no);
      return true;
    }
    auto bad = [&](const std::string& why) {
      error(why, expected, it.command, line_no);
      return true;
    };
    if (!parse_int(f[1], 0, 1, current)) return bad("CURRENT must be 0 or 1");
    if (!parse_int(f[2], 0, 255, it.frame)) return bad("the frame must be a MAV_FRAME number");
    for (std::size_t k = 0; k < 7; ++k) {
      if (!parse_double(f[4 + k], it.params[k]))
        return bad("field " + std::to_string(5 + k) + " ('" + std::string(f[4 + k]) +
                   "') is not a finite number or nan");
    }
    if (!parse_int(f[11], 0, 1, autocontinue)) return bad("AUTOCONTINUE must be 0 or 1");
    it.autocontinue = autocontinue == 1;
    if (expected == 0) {
      set_home(it.params[4], it.params[5], it.params[6]);  // line 0 is the home position
    } else {
      result_.items.push_back(it);
    }
    return true;
  }
};

}  // namespace

ReadResult read_plan(std::string_view text, const std::string& file) {
  return PlanReader(file).read(text);
}

ReadResult read_wpl(std::string_view text, const std::string& file) {
  return WplReader(file).read(text);
}

}  // namespace fms::exchange::detail
