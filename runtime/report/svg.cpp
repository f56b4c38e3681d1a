#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "report/report.h"

namespace fms::report {

namespace {

std::string fmt(const char* format, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, a);
  return buf;
}

}  // namespace

// --svg: a top view (north up, east right) and the altitude over time, reference dashed, flown
// path solid, each mode's goal marked with its mission line.
void write_svg(const std::string& path, const FlightRecorder& recorder,
               const nlohmann::json& summary, const RunInfo& run) {
  const std::vector<VehicleRecord>& vehicles = recorder.vehicles();
  const bool completed = summary["completed"].get<bool>();
  const double flight_time_s = summary["flight_time_s"].get<double>();
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  double n_min = 1e300, n_max = -1e300, e_min = 1e300, e_max = -1e300, alt_max = 1;
  for (const VehicleRecord& v : vehicles) {
    for (const TrackPoint& p : v.track) {
      for (const Eigen::Vector3d& q : {p.flown, p.reference}) {
        n_min = std::min(n_min, q.x());
        n_max = std::max(n_max, q.x());
        e_min = std::min(e_min, q.y());
        e_max = std::max(e_max, q.y());
        alt_max = std::max(alt_max, -q.z());
      }
    }
    // Waypoints the turns cut inside of must still be on the map.
    for (const ModeRecord& m : v.modes) {
      n_min = std::min(n_min, m.goal.x());
      n_max = std::max(n_max, m.goal.x());
      e_min = std::min(e_min, m.goal.y());
      e_max = std::max(e_max, m.goal.y());
    }
  }
  if (n_min > n_max) n_min = n_max = e_min = e_max = 0;
  // Square metres: one scale for both axes, with a margin.
  const double span = std::max({n_max - n_min, e_max - e_min, 10.0}) * 1.15;
  const double n_mid = 0.5 * (n_min + n_max), e_mid = 0.5 * (e_min + e_max);
  const double map = 560, pad = 50, prof_h = 220;
  const double width = map + 2 * pad, height = pad + map + pad + prof_h + pad;
  auto sx = [&](double east) { return pad + (east - e_mid) / span * map + map / 2; };
  auto sy = [&](double north) { return pad + map / 2 - (north - n_mid) / span * map; };
  const double t_max = std::max(flight_time_s, 1.0);
  const double py0 = pad + map + pad;  // top of the altitude panel
  auto px = [&](double t) { return pad + t / t_max * map; };
  auto pz = [&](double alt) { return py0 + prof_h - alt / (alt_max * 1.1) * prof_h; };

  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  std::string title;
  for (const VehicleRecord& v : vehicles) title += (title.empty() ? "" : ", ") + v.name;
  out << "<text x=\"" << pad << "\" y=\"22\" font-size=\"15\" font-weight=\"bold\">fms fly "
      << title << " — " << (completed ? "completed" : "NOT completed") << ", "
      << fmt("%.1f", flight_time_s) << " s</text>\n";
  // Top view frame, a grid every `grid` metres, and the axes' meaning.
  const double grid = span > 200 ? 50 : span > 80 ? 20 : span > 30 ? 10 : 5;
  out << "<rect x=\"" << pad << "\" y=\"" << pad << "\" width=\"" << map << "\" height=\"" << map
      << "\" fill=\"none\" stroke=\"#888\"/>\n";
  for (double e = std::ceil((e_mid - span / 2) / grid) * grid; e <= e_mid + span / 2; e += grid) {
    out << "<line x1=\"" << sx(e) << "\" y1=\"" << pad << "\" x2=\"" << sx(e) << "\" y2=\""
        << pad + map << "\" stroke=\"#eee\"/><text x=\"" << sx(e) + 2 << "\" y=\"" << pad + map - 4
        << "\" fill=\"#999\" font-size=\"10\">" << fmt("%g", e) << "</text>\n";
  }
  for (double n = std::ceil((n_mid - span / 2) / grid) * grid; n <= n_mid + span / 2; n += grid) {
    out << "<line x1=\"" << pad << "\" y1=\"" << sy(n) << "\" x2=\"" << pad + map << "\" y2=\""
        << sy(n) << "\" stroke=\"#eee\"/><text x=\"" << pad + 2 << "\" y=\"" << sy(n) - 2
        << "\" fill=\"#999\" font-size=\"10\">" << fmt("%g", n) << "</text>\n";
  }
  out << "<text x=\"" << pad + map - 150 << "\" y=\"" << pad - 6
      << "\" fill=\"#555\">top view: north up, east right (m)</text>\n";
  // Altitude panel frame.
  out << "<rect x=\"" << pad << "\" y=\"" << py0 << "\" width=\"" << map << "\" height=\"" << prof_h
      << "\" fill=\"none\" stroke=\"#888\"/>\n"
      << "<text x=\"" << pad << "\" y=\"" << py0 - 6
      << "\" fill=\"#555\">altitude (m) over time (s)</text>\n"
      << "<text x=\"" << pad - 4 << "\" y=\"" << pz(alt_max)
      << "\" text-anchor=\"end\" fill=\"#999\""
      << " font-size=\"10\">" << fmt("%.0f", alt_max) << "</text>\n"
      << "<text x=\"" << pad - 4 << "\" y=\"" << pz(0) << "\" text-anchor=\"end\" fill=\"#999\""
      << " font-size=\"10\">0</text>\n"
      << "<text x=\"" << pad + map << "\" y=\"" << py0 + prof_h + 14
      << "\" text-anchor=\"end\" fill=\"#999\" font-size=\"10\">" << fmt("%.0f s", t_max)
      << "</text>\n";

  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const VehicleRecord& v = vehicles[i];
    const bool finished = i < run.finished.size() && run.finished[i];
    const char* c = colours[i % std::size(colours)];
    auto polyline = [&](auto point, const char* extra) {
      out << "<polyline fill=\"none\" stroke=\"" << c << "\" " << extra << " points=\"";
      // At most ~2000 points per line: every tick is more than a picture needs.
      const std::size_t stride = std::max<std::size_t>(1, v.track.size() / 2000);
      for (std::size_t k = 0; k < v.track.size(); k += stride) {
        const auto [x, y] = point(v.track[k]);
        out << fmt("%.1f", x) << ',' << fmt("%.1f", y) << ' ';
      }
      out << "\"/>\n";
    };
    const auto top_ref = [&](const TrackPoint& p) {
      return std::pair{sx(p.reference.y()), sy(p.reference.x())};
    };
    const auto top_flown = [&](const TrackPoint& p) {
      return std::pair{sx(p.flown.y()), sy(p.flown.x())};
    };
    // The reference goes on top, thin and dashed, over a broad pale flown path: where tracking
    // is good the two coincide, and the reference would vanish underneath it.
    polyline(top_flown, "stroke-width=\"3.5\" opacity=\"0.35\"");
    polyline(top_ref, "stroke-width=\"1.2\" stroke-dasharray=\"4,3\"");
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
    // Waypoints: each mode's goal, labelled with its line; the failed one in red. Goals that
    // coincide (take-off, hover and land over one spot; every lap of a repeat) share one
    // circle and one label, so their labels do not print over each other.
    struct GoalMark {
      Eigen::Vector2d at;
      std::string label;
      bool bad = false;
    };
    std::vector<GoalMark> marks;
    for (const ModeRecord& m : v.modes) {
      const Eigen::Vector2d at(m.goal.x(), m.goal.y());
      const std::string name = "L" + std::to_string(m.line) + " " + m.command;
      auto same = std::find_if(marks.begin(), marks.end(),
                               [&](const GoalMark& g) { return (g.at - at).norm() < 1.0; });
      if (same == marks.end()) {
        marks.push_back({at, name, m.status != "done"});
      } else {
        if (same->label.find(name) == std::string::npos) same->label += ", " + name;
        same->bad = same->bad || m.status != "done";
      }
    }
    for (const GoalMark& g : marks) {
      out << "<circle cx=\"" << sx(g.at.y()) << "\" cy=\"" << sy(g.at.x()) << "\" r=\"4\" fill=\""
          << (g.bad ? "#e00" : "white") << "\" stroke=\"" << c << "\"/>"
          << "<text x=\"" << sx(g.at.y()) + 6 << "\" y=\"" << sy(g.at.x()) - 6
          << "\" font-size=\"10\" fill=\"" << c << "\">" << g.label << "</text>\n";
    }
    for (const ModeRecord& m : v.modes) {
      out << "<line x1=\"" << px(m.t_start) << "\" y1=\"" << py0 << "\" x2=\"" << px(m.t_start)
          << "\" y2=\"" << py0 + prof_h << "\" stroke=\"" << c
          << "\" stroke-opacity=\"0.15\"/><text x=\"" << px(m.t_start) + 2 << "\" y=\""
          << py0 + 12 + 11 * static_cast<double>(i) << "\" font-size=\"9\" fill=\"" << c << "\">L"
          << m.line << "</text>\n";
    }
    if (!v.track.empty()) {
      const Eigen::Vector3d& s = v.track.front().flown;
      out << "<rect x=\"" << sx(s.y()) - 4 << "\" y=\"" << sy(s.x()) - 4
          << "\" width=\"8\" height=\"8\" fill=\"" << c << "\"/>\n";
    }
    // Legend.
    const double ly = height - pad + 18 + 0 * static_cast<double>(i);
    const double lx = pad + static_cast<double>(i) * 190;
    out << "<line x1=\"" << lx << "\" y1=\"" << ly - 4 << "\" x2=\"" << lx + 20 << "\" y2=\""
        << ly - 4 << "\" stroke=\"" << c << "\" stroke-width=\"2\"/><text x=\"" << lx + 24
        << "\" y=\"" << ly << "\">" << v.name << (finished ? "" : " (failed)") << "</text>\n";
  }
  out << "<text x=\"" << pad << "\" y=\"" << height - 8
      << "\" fill=\"#555\" font-size=\"11\">solid: flown; dashed: reference; square: start; "
         "circles: mode goals labelled with mission lines</text>\n</svg>\n";
}

}  // namespace fms::report
