#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "report/report.h"
#include "report/svg_draw.h"

namespace fms::report {

namespace {

// A number for an SVG attribute.
std::string num(double v) {
  return svg_number(v);
}

// The index of the track point nearest time t (the track is in time order).
std::size_t at_time(const std::vector<TrackPoint>& track, double t) {
  const auto it = std::lower_bound(track.begin(), track.end(), t,
                                   [](const TrackPoint& p, double v) { return p.t < v; });
  if (it == track.end()) return track.size() - 1;
  const std::size_t k = static_cast<std::size_t>(it - track.begin());
  return k > 0 && t - track[k - 1].t < it->t - t ? k - 1 : k;
}

// A placed label: text in `box`; a thin leader to its anchor when it sits away from it.
void draw_label(std::ostream& out, const LabelBox& box, double ax, double ay,
                const std::string& text, double font_px, const std::string& colour) {
  const double nx = std::clamp(ax, box.x0, box.x1), ny = std::clamp(ay, box.y0, box.y1);
  if (std::hypot(nx - ax, ny - ay) > 14) {
    out << "<line x1=\"" << num(ax) << "\" y1=\"" << num(ay) << "\" x2=\"" << num(nx) << "\" y2=\""
        << num(ny) << "\" stroke=\"#999\" stroke-width=\"0.6\"/>";
  }
  out << "<text class=\"label\" x=\"" << num(text_x(box)) << "\" y=\""
      << num(text_baseline(box, font_px)) << "\" font-size=\"" << num(font_px) << "\" fill=\""
      << colour << "\">" << xml_escape(text) << "</text>\n";
}

// A red cross: the failsafe marker.
void draw_cross(std::ostream& out, double x, double y, double r) {
  for (double s : {1.0, -1.0}) {
    out << "<line x1=\"" << num(x - r) << "\" y1=\"" << num(y - s * r) << "\" x2=\"" << num(x + r)
        << "\" y2=\"" << num(y + s * r) << "\" stroke=\"white\" stroke-width=\"4.5\"/>";
  }
  for (double s : {1.0, -1.0}) {
    out << "<line x1=\"" << num(x - r) << "\" y1=\"" << num(y - s * r) << "\" x2=\"" << num(x + r)
        << "\" y2=\"" << num(y + s * r) << "\" stroke=\"" << kFailColour
        << "\" stroke-width=\"2.5\"/>";
  }
  out << "\n";
}

LabelBox around(double x, double y, double r) {
  return {x - r, y - r, x + r, y + r};
}

// The text cut to `chars` characters, with an ellipsis.
std::string shorten(const std::string& s, std::size_t chars) {
  if (s.size() <= chars || chars < 2) return s;
  std::size_t cut = chars - 1;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // UTF-8
  return s.substr(0, cut) + "\xE2\x80\xA6";
}

const nlohmann::json& vehicle_summary(const nlohmann::json& summary, std::size_t i) {
  static const nlohmann::json kNone = nlohmann::json::object();
  if (!summary.is_object() || !summary.contains("vehicles")) return kNone;
  const nlohmann::json& v = summary["vehicles"];
  return v.is_array() && i < v.size() && v[i].is_object() ? v[i] : kNone;
}

// The text in lines of at most `chars` characters, broken at spaces; at most `max_lines`, the
// last one cut short if there is more.
std::vector<std::string> wrap(const std::string& text, std::size_t chars, std::size_t max_lines) {
  std::vector<std::string> lines;
  std::istringstream words(text);
  std::string line;
  for (std::string w; words >> w;) {
    if (!line.empty() && line.size() + 1 + w.size() > chars) {
      lines.push_back(line);
      line.clear();
    }
    line += (line.empty() ? "" : " ") + w;
  }
  if (!line.empty() || lines.empty()) lines.push_back(line);
  for (std::string& l : lines) l = shorten(l, chars);
  if (lines.size() > max_lines) {
    lines.resize(max_lines);
    lines.back() = shorten(lines.back() + " \xE2\x80\xA6", chars);
  }
  return lines;
}

// Each mode's goal, once per spot: goals that coincide (take-off, hover and land over one
// spot; every lap of a repeat) share one circle and one label.
struct GoalMark {
  Eigen::Vector2d at;
  std::string label;
  bool bad = false;
  int count = 1;                     // modes sharing the spot
  std::vector<std::string> shorter;  // the label cut down, for a crowded picture
};

std::vector<GoalMark> goal_marks(const VehicleRecord& v, const MissionSource& source) {
  std::vector<GoalMark> marks;
  for (const ModeRecord& m : v.modes) {
    const Eigen::Vector2d at(m.goal.x(), m.goal.y());
    const std::string name = source.line_label(m.line, m.source) + " " + m.command;
    auto same = std::find_if(marks.begin(), marks.end(),
                             [&](const GoalMark& g) { return (g.at - at).norm() < 1.0; });
    if (same == marks.end()) {
      marks.push_back({at, name, m.status != "done", 1, {}});
    } else {
      if (same->label.find(name) == std::string::npos) {
        same->label += ", " + name;
        ++same->count;
      }
      same->bad = same->bad || m.status != "done";
    }
  }
  for (GoalMark& g : marks) {
    if (g.count > 1) {
      g.shorter.push_back(g.label.substr(0, g.label.find(", ")) + " +" +
                          std::to_string(g.count - 1));
    }
  }
  return marks;
}

}  // namespace

// --svg: a top view (north up, east right) and the altitude over time, reference dashed, flown
// path solid, ticks along the track, each mode's goal marked with its mission line, the fence,
// failsafes, and a legend.
Result<> write_svg(const std::string& path, const FlightRecorder& recorder,
                   const nlohmann::json& summary, const RunInfo& run,
                   const FlightContext& context) {
  const std::vector<VehicleRecord>& vehicles = recorder.vehicles();
  // The verdict, in the word of the summary's outcome (--json's, and the text summary's):
  // completed, deviated, failsafe, aborted, not finished, rejected. A summary without one (a
  // hand-made record) says whether it completed.
  const std::string verdict =
      summary.contains("outcome") && summary["outcome"].is_string()
          ? summary["outcome"].get<std::string>()
          : (summary.value("completed", false) ? "completed" : "NOT completed");
  const double flight_time_s = summary.value("flight_time_s", 0.0);
  std::vector<MissionSource> sources;
  for (std::size_t i = 0; i < vehicles.size(); ++i) sources.push_back(context.mission(i));

  // ---- bounds of the top view: tracks, goals, failsafes, and the fence edges near them ----
  double n_min = 1e300, n_max = -1e300, e_min = 1e300, e_max = -1e300, alt_max = 1;
  const auto include = [&](const Eigen::Vector3d& q) {
    n_min = std::min(n_min, q.x());
    n_max = std::max(n_max, q.x());
    e_min = std::min(e_min, q.y());
    e_max = std::max(e_max, q.y());
  };
  for (const VehicleRecord& v : vehicles) {
    for (const TrackPoint& p : v.track) {
      include(p.flown);
      include(p.reference);
      alt_max = std::max({alt_max, -p.flown.z(), -p.reference.z()});
    }
    // Waypoints the turns cut inside of must still be on the map.
    for (const ModeRecord& m : v.modes) include(m.goal);
    if (v.failsafe_t_s >= 0) include(v.failsafe_at);
  }
  if (n_min > n_max) n_min = n_max = e_min = e_max = 0;
  const profile::Geofence& fence = context.profile.geofence;
  bool fence_in_view = false, fence_seen = false;  // wholly, partly
  if (context.has_profile) {
    // An edge within half the flight's extent (at least 20 m) of it is brought into view; the
    // default +-500 m box around a 40 m flight is not, and the legend says where it is.
    const double near = std::max(0.5 * std::max(n_max - n_min, e_max - e_min), 20.0);
    const double n0 = n_min, n1 = n_max, e0 = e_min, e1 = e_max;
    if (fence.x_max_m - n1 <= near) n_max = std::max(n_max, fence.x_max_m);
    if (n0 - fence.x_min_m <= near) n_min = std::min(n_min, fence.x_min_m);
    if (fence.y_max_m - e1 <= near) e_max = std::max(e_max, fence.y_max_m);
    if (e0 - fence.y_min_m <= near) e_min = std::min(e_min, fence.y_min_m);
  }
  // Square metres: one scale for both axes, with a margin.
  const double span = std::max({n_max - n_min, e_max - e_min, 10.0}) * 1.15;
  const double n_mid = 0.5 * (n_min + n_max), e_mid = 0.5 * (e_min + e_max);
  const double map = 560, pad = 50, prof_h = 220;
  const double width = map + 2 * pad;
  auto sx = [&](double east) { return pad + (east - e_mid) / span * map + map / 2; };
  auto sy = [&](double north) { return pad + map / 2 - (north - n_mid) / span * map; };
  if (context.has_profile) {
    const bool n_edge = sy(fence.x_max_m) >= pad - 0.5,
               s_edge = sy(fence.x_min_m) <= pad + map + 0.5;
    const bool w_edge = sx(fence.y_min_m) >= pad - 0.5,
               e_edge = sx(fence.y_max_m) <= pad + map + 0.5;
    fence_in_view = n_edge && s_edge && w_edge && e_edge;
    fence_seen = n_edge || s_edge || w_edge || e_edge;
  }
  const double t_max = std::max(flight_time_s, 1.0);
  const double py0 = pad + map + pad;  // top of the altitude panel
  const profile::VehicleProfile& prof = context.profile;
  if (context.has_profile && prof.ceiling_m <= 1.5 * alt_max)
    alt_max = std::max(alt_max, prof.ceiling_m);
  const double alt_top = alt_max * 1.1;
  auto px = [&](double t) { return pad + t / t_max * map; };
  auto pz = [&](double alt) { return py0 + prof_h - alt / alt_top * prof_h; };
  // Ticks every time_step s (about eight over the flight); the heading looked at 20 times as
  // often.
  const double time_step = nice_time_step(t_max / 8);
  const double heading_step = time_step / 20;

  std::ostringstream out;  // the body; the header, which needs the height, goes first at the end
  std::string names;
  for (const VehicleRecord& v : vehicles) names += (names.empty() ? "" : ", ") + v.name;
  // The title fits the picture: long paths give way to the files' names, those to a count.
  if (names.size() > 24) {
    names.clear();
    for (const VehicleRecord& v : vehicles)
      names += (names.empty() ? "" : ", ") + v.name.substr(v.name.find_last_of('/') + 1);
  }
  if (names.size() > 24) names = std::to_string(vehicles.size()) + " missions";
  out << "<text x=\"" << pad << "\" y=\"22\" font-size=\"15\" font-weight=\"bold\">"
      << xml_escape(context.title + " " + names + " \xE2\x80\x94 " + verdict + ", " +
                    fixed(flight_time_s, 1) + " s")
      << "</text>\n";

  // ---- the top view: frame, fence, grid ----
  LabelPlacer map_labels({pad, pad, pad + map, pad + map});
  out << "<defs><clipPath id=\"mapclip\"><rect x=\"" << pad << "\" y=\"" << pad << "\" width=\""
      << map << "\" height=\"" << map << "\"/></clipPath></defs>\n";
  out << "<g clip-path=\"url(#mapclip)\">\n";
  if (context.has_profile) {
    // Outside the fence shaded (the map's rectangle minus the fence's), the fence dash-dotted.
    const double fx0 = std::clamp(sx(fence.y_min_m), pad - 10, pad + map + 10);
    const double fx1 = std::clamp(sx(fence.y_max_m), pad - 10, pad + map + 10);
    const double fy0 = std::clamp(sy(fence.x_max_m), pad - 10, pad + map + 10);
    const double fy1 = std::clamp(sy(fence.x_min_m), pad - 10, pad + map + 10);
    out << "<path id=\"outside-fence\" fill=\"#efe9df\" fill-rule=\"evenodd\" d=\"M" << pad - 10
        << ',' << pad - 10 << "H" << pad + map + 10 << "V" << pad + map + 10 << "H" << pad - 10
        << "Z M" << num(fx0) << ',' << num(fy0) << "H" << num(fx1) << "V" << num(fy1) << "H"
        << num(fx0) << "Z\"/>\n";
    out << "<polygon id=\"geofence\" fill=\"none\" stroke=\"#333\" stroke-width=\"1.5\" "
           "stroke-dasharray=\"10,3,2,3\" points=\""
        << num(sx(fence.y_min_m)) << ',' << num(sy(fence.x_max_m)) << ' ' << num(sx(fence.y_max_m))
        << ',' << num(sy(fence.x_max_m)) << ' ' << num(sx(fence.y_max_m)) << ','
        << num(sy(fence.x_min_m)) << ' ' << num(sx(fence.y_min_m)) << ',' << num(sy(fence.x_min_m))
        << "\"/>\n";
  }
  // A grid every `grid` metres, numbered along the bottom and the left edge.
  const double grid = nice_step(span / 8);
  const auto k_first = [&](double lo) { return static_cast<long>(std::ceil(lo / grid - 1e-9)); };
  for (long k = k_first(e_mid - span / 2); k * grid <= e_mid + span / 2; ++k) {
    const double e = static_cast<double>(k) * grid;
    const std::string t = axis_label(e, 1);
    out << "<line x1=\"" << num(sx(e)) << "\" y1=\"" << pad << "\" x2=\"" << num(sx(e))
        << "\" y2=\"" << pad + map << "\" stroke=\"#ddd\" stroke-width=\"0.7\"/>";
    if (sx(e) + 2 + text_box(0, 0, t, 10).width() < pad + map) {
      out << "<text x=\"" << num(sx(e) + 2) << "\" y=\"" << pad + map - 4
          << "\" fill=\"#888\" font-size=\"10\">" << t << "</text>";
      map_labels.reserve(text_box(sx(e) + 2, pad + map - 4, t, 10));
    }
    out << "\n";
  }
  for (long k = k_first(n_mid - span / 2); k * grid <= n_mid + span / 2; ++k) {
    const double n = static_cast<double>(k) * grid;
    const std::string t = axis_label(n, 1);
    out << "<line x1=\"" << pad << "\" y1=\"" << num(sy(n)) << "\" x2=\"" << pad + map << "\" y2=\""
        << num(sy(n)) << "\" stroke=\"#ddd\" stroke-width=\"0.7\"/>";
    // Clear of the top edge and of the east numbers along the bottom.
    if (sy(n) - 12 > pad && sy(n) - 2 < pad + map - 16) {
      out << "<text x=\"" << pad + 2 << "\" y=\"" << num(sy(n) - 2)
          << "\" fill=\"#888\" font-size=\"10\">" << t << "</text>";
      map_labels.reserve(text_box(pad + 2, sy(n) - 2, t, 10));
    }
    out << "\n";
  }

  // ---- per vehicle on the top view: paths, heading and time ticks, markers ----
  struct PendingLabel {
    double x, y;
    std::string text;
    double font;
    std::string colour;
    int priority;  // lower first
    // Shorter texts to try, in order, where the full one finds no room (a spot many modes
    // share: "L2 TakeoffTo, L3 FlyTo, ..." -> "L2 TakeoffTo +4").
    std::vector<std::string> shorter = {};
  };
  std::vector<PendingLabel> pending;
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const VehicleRecord& v = vehicles[i];
    if (v.track.empty() && v.modes.empty()) continue;
    const std::string c = vehicle_colour(i);
    auto polyline = [&](auto point, const char* extra) {
      out << "<polyline fill=\"none\" stroke=\"" << c << "\" " << extra << " points=\"";
      // At most ~2000 points per line: every tick is more than a picture needs.
      const std::size_t stride = std::max<std::size_t>(1, v.track.size() / 2000);
      for (std::size_t k = 0; k < v.track.size(); k += stride) {
        const auto [x, y] = point(v.track[k]);
        out << num(x) << ',' << num(y) << ' ';
      }
      out << "\"/>\n";
    };
    // The reference goes on top, thin and dashed, over a broad pale flown path: where tracking
    // is good the two coincide, and the reference would vanish underneath it.
    polyline(
        [&](const TrackPoint& p) {
          return std::pair{sx(p.flown.y()), sy(p.flown.x())};
        },
        "stroke-width=\"3.5\" opacity=\"0.35\"");
    polyline(
        [&](const TrackPoint& p) {
          return std::pair{sx(p.reference.y()), sy(p.reference.x())};
        },
        "stroke-width=\"1.2\" stroke-dasharray=\"4,3\"");
    std::ostringstream arrows;
    // Labels keep off the flown path: a small box every few pixels along it.
    double kept_x = -1e9, kept_y = -1e9;
    for (const TrackPoint& p : v.track) {
      const double x = sx(p.flown.y()), y = sy(p.flown.x());
      if (std::hypot(x - kept_x, y - kept_y) < 5) continue;
      kept_x = x, kept_y = y;
      map_labels.reserve(around(x, y, 2.5));
    }
    if (!v.track.empty()) {
      // Heading ticks: a small arrowhead on the track pointing where the nose points (seen even
      // where it lies along the track), skipped where the last one already says the same
      // (hovering without turning).
      arrows << "<g class=\"heading\" fill=\"#222\" fill-opacity=\"0.75\" stroke=\"white\" "
                "stroke-width=\"0.5\">";
      // One every half time step at most, 24 px apart, and wherever the nose has turned 45
      // degrees since the last (a turn on the spot fans out).
      double last_x = -1e9, last_y = -1e9, last_psi = 1e9, arrow_t = -1e9;
      for (long k = 0; static_cast<double>(k) * heading_step <= v.track.back().t + 1e-9; ++k) {
        const TrackPoint& p = v.track[at_time(v.track, static_cast<double>(k) * heading_step)];
        const double x = sx(p.flown.y()), y = sy(p.flown.x());
        const double turned = std::fabs(std::remainder(p.psi - last_psi, 2 * std::numbers::pi));
        const bool moved =
            std::hypot(x - last_x, y - last_y) >= 24 && p.t - arrow_t >= time_step / 2;
        if (!moved && !(turned >= std::numbers::pi / 4)) continue;
        last_x = x, last_y = y, last_psi = p.psi, arrow_t = p.t;
        // Page directions: the nose (north is up) and across it.
        const double hx = std::sin(p.psi), hy = -std::cos(p.psi);
        arrows << "<polygon points=\"" << num(x + 7 * hx) << ',' << num(y + 7 * hy) << ' '
               << num(x - 3 * hx - 3 * hy) << ',' << num(y - 3 * hy + 3 * hx) << ' '
               << num(x - 3 * hx + 3 * hy) << ',' << num(y - 3 * hy - 3 * hx) << "\"/>";
      }
      arrows << "</g>\n";
      // Time ticks: a dot every time_step s, labelled with the time; ticks at one spot (a
      // hover) share a dot and a label, "10-30 s".
      double group_x = 0, group_y = 0, first_t = -1, last_t = -1;
      const auto flush = [&] {
        if (first_t < 0) return;
        out << "<circle class=\"time-tick\" cx=\"" << num(group_x) << "\" cy=\"" << num(group_y)
            << "\" r=\"2.5\" fill=\"" << c << "\" stroke=\"white\" stroke-width=\"0.8\"/>";
        map_labels.reserve(around(group_x, group_y, 3));
        const std::string when =
            last_t > first_t ? axis_label(first_t, 1) + "\xE2\x80\x93" + axis_label(last_t, 1)
                             : axis_label(first_t, 1);
        pending.push_back({group_x, group_y, when + " s", 9, "#444", 3});
      };
      for (long k = 1; static_cast<double>(k) * time_step <= v.track.back().t + 1e-9; ++k) {
        const double t = static_cast<double>(k) * time_step;
        const TrackPoint& p = v.track[at_time(v.track, t)];
        const double x = sx(p.flown.y()), y = sy(p.flown.x());
        if (first_t >= 0 && std::hypot(x - group_x, y - group_y) < 8) {
          last_t = t;
          continue;
        }
        flush();
        group_x = x, group_y = y, first_t = last_t = t;
      }
      flush();
      out << "\n";
      const Eigen::Vector3d& s = v.track.front().flown;
      out << "<rect class=\"start\" x=\"" << num(sx(s.y()) - 4) << "\" y=\"" << num(sy(s.x()) - 4)
          << "\" width=\"8\" height=\"8\" fill=\"" << c << "\"/>\n";
      map_labels.reserve(around(sx(s.y()), sy(s.x()), 5));
    }
    // Waypoints: each mode's goal, labelled with its line (its item, imported); the ones that
    // did not finish filled red.
    for (const GoalMark& g : goal_marks(v, sources[i])) {
      const double x = sx(g.at.y()), y = sy(g.at.x());
      out << "<circle class=\"goal\" cx=\"" << num(x) << "\" cy=\"" << num(y)
          << "\" r=\"4\" fill=\"" << (g.bad ? kFailColour : "white") << "\" stroke=\"" << c
          << "\" stroke-width=\"1.5\"/>\n";
      map_labels.reserve(around(x, y, 5));
      pending.push_back({x, y, g.label, 10, c, 2, g.shorter});
    }
    out << arrows.str();  // over the goals' circles: a turn on the spot shows around them
    if (v.failsafe_t_s >= 0) {
      const double x = sx(v.failsafe_at.y()), y = sy(v.failsafe_at.x());
      draw_cross(out, x, y, 6);
      map_labels.reserve(around(x, y, 7));
      // The reason in full is in the legend.
      pending.push_back({x, y, shorten("failsafe: " + v.failsafe, 48), 10.5, kFailColour, 1});
    }
  }
  out << "</g>\n";
  out << "<rect x=\"" << pad << "\" y=\"" << pad << "\" width=\"" << map << "\" height=\"" << map
      << "\" fill=\"none\" stroke=\"#888\"/>\n";
  out << "<text x=\"" << pad + map << "\" y=\"" << pad - 6
      << "\" text-anchor=\"end\" fill=\"#555\">top view: north up, east right (m)</text>\n";
  // Labels, the most important first: failsafes, goals, times.
  std::stable_sort(
      pending.begin(), pending.end(),
      [](const PendingLabel& a, const PendingLabel& b) { return a.priority < b.priority; });
  for (const PendingLabel& l : pending) {
    std::vector<std::string> texts = {l.text};
    texts.insert(texts.end(), l.shorter.begin(), l.shorter.end());
    for (const std::string& text : texts) {
      if (const auto b = map_labels.place(l.x, l.y, text, l.font)) {
        draw_label(out, *b, l.x, l.y, text, l.font, l.colour);
        break;
      }
    }
  }

  // ---- the altitude panel ----
  LabelPlacer alt_labels({pad, py0, pad + map, py0 + prof_h});
  out << "<text x=\"" << pad << "\" y=\"" << py0 - 6
      << "\" fill=\"#555\">altitude (m) over time (s)</text>\n";
  const double alt_step = nice_step(alt_top / 5);
  for (long k = 0; static_cast<double>(k) * alt_step <= alt_top + 1e-9; ++k) {
    const double a = static_cast<double>(k) * alt_step;
    out << "<line x1=\"" << pad << "\" y1=\"" << num(pz(a)) << "\" x2=\"" << pad + map << "\" y2=\""
        << num(pz(a)) << "\" stroke=\"#eee\"/><text x=\"" << pad - 4 << "\" y=\""
        << num(pz(a) + 3.5) << "\" text-anchor=\"end\" fill=\"#888\" font-size=\"10\">"
        << axis_label(a, 1) << "</text>\n";
  }
  for (long k = 0; static_cast<double>(k) * time_step <= t_max + 1e-9; ++k) {
    const double t = static_cast<double>(k) * time_step;
    out << "<line class=\"time-axis\" x1=\"" << num(px(t)) << "\" y1=\"" << py0 + prof_h
        << "\" x2=\"" << num(px(t)) << "\" y2=\"" << py0 + prof_h + 4
        << "\" stroke=\"#888\"/><text x=\"" << num(px(t)) << "\" y=\"" << py0 + prof_h + 15
        << "\" text-anchor=\"middle\" fill=\"#888\" font-size=\"10\">" << axis_label(t, 1)
        << "</text>\n";
  }
  out << "<text x=\"" << pad + map << "\" y=\"" << py0 + prof_h + 28
      << "\" text-anchor=\"end\" fill=\"#888\" font-size=\"10\">time (s)</text>\n";
  if (context.has_profile) {
    for (const auto& [alt, name] :
         {std::pair{prof.floor_m, "floor"}, {prof.ceiling_m, "ceiling"}}) {
      if (alt > alt_top) continue;
      out << "<line class=\"" << name << "\" x1=\"" << pad << "\" y1=\"" << num(pz(alt))
          << "\" x2=\"" << pad + map << "\" y2=\"" << num(pz(alt))
          << "\" stroke=\"#333\" stroke-width=\"1\" stroke-dasharray=\"10,3,2,3\"/>\n";
      const std::string text = std::string(name) + " " + axis_label(alt, 1) + " m";
      const LabelBox b =
          text_box(pad + map - text_box(0, 0, text, 9).width() - 3, pz(alt) - 3, text, 9);
      if (const auto placed = alt_labels.place_first({b}))
        draw_label(out, *placed, placed->x0, placed->y1, text, 9, "#555");
    }
  }
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const VehicleRecord& v = vehicles[i];
    const std::string c = vehicle_colour(i);
    auto polyline = [&](auto point, const char* extra) {
      out << "<polyline fill=\"none\" stroke=\"" << c << "\" " << extra << " points=\"";
      const std::size_t stride = std::max<std::size_t>(1, v.track.size() / 2000);
      for (std::size_t k = 0; k < v.track.size(); k += stride) {
        const auto [x, y] = point(v.track[k]);
        out << num(x) << ',' << num(y) << ' ';
      }
      out << "\"/>\n";
    };
    polyline(
        [&](const TrackPoint& p) {
          return std::pair{px(p.t), pz(-p.reference.z())};
        },
        "stroke-width=\"1.2\" stroke-dasharray=\"5,4\" opacity=\"0.7\"");
    polyline(
        [&](const TrackPoint& p) {
          return std::pair{px(p.t), pz(-p.flown.z())};
        },
        "stroke-width=\"2\"");
    if (!v.track.empty()) {
      for (double t = time_step; t <= v.track.back().t + 1e-9; t += time_step) {
        const TrackPoint& p = v.track[at_time(v.track, t)];
        out << "<circle class=\"time-tick\" cx=\"" << num(px(p.t)) << "\" cy=\""
            << num(pz(-p.flown.z())) << "\" r=\"2.2\" fill=\"" << c
            << "\" stroke=\"white\" stroke-width=\"0.8\"/>";
      }
      out << "\n";
    }
    // Where each mode started: a faint line, and its line (item) in a free row at the top.
    for (const ModeRecord& m : v.modes) {
      const double x = px(m.t_start);
      out << "<line x1=\"" << num(x) << "\" y1=\"" << py0 << "\" x2=\"" << num(x) << "\" y2=\""
          << py0 + prof_h << "\" stroke=\"" << c << "\" stroke-opacity=\"0.15\"/>";
      const std::string text = sources[i].line_label(m.line, m.source);
      std::vector<LabelBox> rows;
      for (int r = 0; r < 6; ++r) rows.push_back(text_box(x + 2, py0 + 11 + 10 * r, text, 9));
      if (const auto b = alt_labels.place_first(rows))
        draw_label(out, *b, b->x0, b->y1, text, 9, c);
      out << "\n";
    }
    if (v.failsafe_t_s >= 0) {
      const double x = px(v.failsafe_t_s), y = pz(-v.failsafe_at.z());
      out << "<line class=\"failsafe-time\" x1=\"" << num(x) << "\" y1=\"" << py0 << "\" x2=\""
          << num(x) << "\" y2=\"" << py0 + prof_h << "\" stroke=\"" << kFailColour
          << "\" stroke-dasharray=\"3,2\"/>";
      draw_cross(out, x, y, 5);
      alt_labels.reserve(around(x, y, 6));
      if (const auto b = alt_labels.place(x, y, "failsafe", 10))
        draw_label(out, *b, x, y, "failsafe", 10, kFailColour);
    }
  }
  out << "<rect x=\"" << pad << "\" y=\"" << py0 << "\" width=\"" << map << "\" height=\"" << prof_h
      << "\" fill=\"none\" stroke=\"#888\"/>\n";

  // ---- the legend: one line per vehicle, then the key ----
  double ly = py0 + prof_h + 50;
  const double legend_font = 11;
  const auto max_chars = static_cast<std::size_t>((map - 30) / (0.62 * legend_font));
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const VehicleRecord& v = vehicles[i];
    const bool finished = i < run.finished.size() && run.finished[i];
    // The summary's outcome when it has one (completed, deviated, ..., failsafe), and why.
    const nlohmann::json& vs = vehicle_summary(summary, i);
    const std::string outcome =
        vs.contains("outcome") && vs["outcome"].is_string() ? vs["outcome"].get<std::string>() : "";
    std::string status = !outcome.empty() ? outcome : finished ? "finished" : "not finished";
    const bool good = outcome.empty() ? finished && v.failsafe_t_s < 0 : outcome == "completed";
    if (outcome == "deviated" && vs.contains("path") && vs["path"].contains("deviation") &&
        vs["path"]["deviation"].is_string())
      status += ": " + vs["path"]["deviation"].get<std::string>();
    if (v.failsafe_t_s >= 0) {
      status += outcome == "failsafe" ? " at " : "; failsafe at ";
      status += fixed(v.failsafe_t_s, 1) + " s";
      if (v.failsafe_line > 0) status += " (" + sources[i].line_label(v.failsafe_line) + ")";
      status += ": " + v.failsafe;
    }
    // Wrapped at spaces, so that a long failsafe reason is read in full.
    const std::vector<std::string> lines = wrap(v.name + " \xE2\x80\x94 " + status, max_chars, 4);
    out << "<g class=\"legend\"><line x1=\"" << pad << "\" y1=\"" << ly - 4 << "\" x2=\""
        << pad + 22 << "\" y2=\"" << ly - 4 << "\" stroke=\"" << vehicle_colour(i)
        << "\" stroke-width=\"3\"/>";
    for (std::size_t k = 0; k < lines.size(); ++k) {
      if (k > 0) ly += 14;
      out << "<text x=\"" << pad + 28 << "\" y=\"" << ly << "\" font-size=\"" << legend_font << "\""
          << (good ? "" : std::string(" fill=\"") + kFailColour + "\"") << ">"
          << xml_escape(lines[k]) << "</text>";
    }
    out << "</g>\n";
    ly += 16;
  }
  // The key: each symbol as drawn, then what it means; wrapped to the picture's width.
  double kx = pad;
  ly += 4;
  const auto key = [&](const std::function<void(double x, double y)>& symbol,
                       const std::string& text) {
    const double w = 22 + text_box(0, 0, text, 10).width() + 14;
    if (kx + w > pad + map && kx > pad) {
      kx = pad;
      ly += 16;
    }
    symbol(kx, ly - 4);
    out << "<text x=\"" << num(kx + 20) << "\" y=\"" << ly << "\" font-size=\"10\" fill=\"#555\">"
        << xml_escape(text) << "</text>\n";
    kx += w;
  };
  const std::string grey = "#555";
  key(
      [&](double x, double y) {
        out << "<line x1=\"" << x << "\" y1=\"" << y << "\" x2=\"" << x + 16 << "\" y2=\"" << y
            << "\" stroke=\"" << grey << "\" stroke-width=\"3.5\" opacity=\"0.35\"/>";
      },
      "flown");
  key(
      [&](double x, double y) {
        out << "<line x1=\"" << x << "\" y1=\"" << y << "\" x2=\"" << x + 16 << "\" y2=\"" << y
            << "\" stroke=\"" << grey << "\" stroke-width=\"1.2\" stroke-dasharray=\"4,3\"/>";
      },
      "reference");
  key(
      [&](double x, double y) {
        out << "<rect x=\"" << x + 4 << "\" y=\"" << y - 4 << "\" width=\"8\" height=\"8\" fill=\""
            << grey << "\"/>";
      },
      "start");
  key(
      [&](double x, double y) {
        out << "<circle cx=\"" << x + 8 << "\" cy=\"" << y << "\" r=\"4\" fill=\"white\" stroke=\""
            << grey << "\" stroke-width=\"1.5\"/>";
      },
      "mode goal (mission line, or item of an imported mission)");
  key(
      [&](double x, double y) {
        out << "<circle cx=\"" << x + 8 << "\" cy=\"" << y << "\" r=\"4\" fill=\"" << kFailColour
            << "\" stroke=\"" << grey << "\" stroke-width=\"1.5\"/>";
      },
      "mode not finished");
  key([&](double x, double y) { draw_cross(out, x + 8, y, 5); }, "failsafe");
  key(
      [&](double x, double y) {
        out << "<circle cx=\"" << x + 8 << "\" cy=\"" << y << "\" r=\"2.5\" fill=\"" << grey
            << "\"/>";
      },
      "every " + axis_label(time_step, 1) + " s");
  key(
      [&](double x, double y) {
        out << "<polygon points=\"" << x + 16 << ',' << y << ' ' << x + 5 << ',' << y - 3.5 << ' '
            << x + 5 << ',' << y + 3.5 << "\" fill=\"#222\" fill-opacity=\"0.75\"/>";
      },
      "heading");
  if (context.has_profile) {
    std::string text = "geofence N " + axis_label(fence.x_min_m, 1) + ".." +
                       axis_label(fence.x_max_m, 1) + ", E " + axis_label(fence.y_min_m, 1) + ".." +
                       axis_label(fence.y_max_m, 1) + " m";
    if (!fence_in_view) text += fence_seen ? " (partly beyond the view)" : " (beyond the view)";
    key(
        [&](double x, double y) {
          out << "<rect x=\"" << x << "\" y=\"" << y - 5 << "\" width=\"16\" height=\"10\" "
              << "fill=\"#efe9df\" stroke=\"#333\" stroke-dasharray=\"5,2,1,2\"/>";
        },
        text);
  }
  const std::size_t left_out = map_labels.left_out() + alt_labels.left_out();
  if (left_out > 0) {
    ly += 16;
    out << "<text x=\"" << pad << "\" y=\"" << ly << "\" font-size=\"10\" fill=\"#555\">"
        << left_out << " label" << (left_out == 1 ? "" : "s")
        << " left out where there was no room (fms fly --json lists every mode)</text>\n";
  }
  const double height = ly + 18;

  return write_svg_file(path, svg_open(width, height) + out.str() + "</svg>\n");
}

}  // namespace fms::report
