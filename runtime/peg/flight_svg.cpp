// The flown game's SVG (fms peg fly --svg).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "peg/flight.h"
#include "report/svg_draw.h"

namespace fms::peg {

namespace {

// A five-pointed star of outer radius r at (x, y): the capture.
std::string star(double x, double y, double r) {
  std::string points;
  for (int k = 0; k < 10; ++k) {
    const double a = -0.5 * std::numbers::pi + k * std::numbers::pi / 5;
    const double rr = k % 2 == 0 ? r : 0.45 * r;
    points += report::svg_number(x + rr * std::cos(a)) + "," +
              report::svg_number(y + rr * std::sin(a)) + " ";
  }
  return points;
}

}  // namespace

// The flown game's picture, drawn with the reports' pieces (report/svg_draw.h).
void write_flight_svg(const std::string& path, const FlightTrace& t, const FlightResult& r) {
  // Map north/east to the page: east right, north up, the grid 600 px wide, room above it for
  // the title and the column numbers, left of it for the row numbers, below it for the legend.
  const int n = t.grid;
  const double side = n * t.cell;
  const double map = 600.0, scale = map / side, left = 34.0, top = 60.0, right = 16.0;
  const double north0 = t.centre.x() + 0.5 * side, east0 = t.centre.y() - 0.5 * side;
  const auto page = [&](const Eigen::Vector2d& ne) {
    return Eigen::Vector2d(left + (ne.y() - east0) * scale, top + (north0 - ne.x()) * scale);
  };
  const auto px = [&](const Eigen::Vector2d& ne) {
    const Eigen::Vector2d p = page(ne);
    return report::svg_number(p.x()) + "," + report::svg_number(p.y());
  };
  const auto centre = [&](Cell c) {
    const double mid = 0.5 * (n + 1);
    return Eigen::Vector2d(t.centre.x() + t.cell * (mid - c.y),
                           t.centre.y() + t.cell * (c.x - mid));
  };
  const std::size_t pursuers = t.tracks.size();
  const double w = left + map + right;
  const double legend_top = top + map + 28;
  const double height = legend_top + 18.0 * static_cast<double>(pursuers + 3) + 24;
  std::ostringstream o;
  // The title says how the game ended, at which step and by whom.
  std::string title = std::string("fms peg fly: ") + to_string(r.phase);
  char b[256];
  if (r.phase != FlightPhase::kTakeoff) {
    std::snprintf(b, sizeof b, " at step %d, %.1f s flown", r.step, r.time_flown_s);
    title += b;
  }
  if (r.captured_by >= 0 && static_cast<std::size_t>(r.captured_by) < r.names.size())
    title += " by " + r.names[static_cast<std::size_t>(r.captured_by)];
  o << report::svg_open(w, height, title);
  o << "<text id=\"title\" x=\"" << left << "\" y=\"24\" font-size=\"15\" font-weight=\"bold\">"
    << report::xml_escape(title) << "</text>\n";
  // The map shaded from its least likely cell (white) to its likeliest (blue), sqrt so that the
  // rest still shows after a detection peaks it; a uniform map (nothing learnt) stays white.
  double most = 0.0, least = t.final_map.empty() ? 0.0 : t.final_map.front();
  for (double p : t.final_map) most = std::max(most, p), least = std::min(least, p);
  const double cpx = t.cell * scale;
  o << "<g id=\"map\" stroke=\"none\">\n";
  for (int y = 1; y <= n; ++y)
    for (int x = 1; x <= n; ++x) {
      const std::size_t i = static_cast<std::size_t>(y - 1) * n + static_cast<std::size_t>(x - 1);
      const double p = i < t.final_map.size() && most > least
                           ? std::sqrt((t.final_map[i] - least) / (most - least))
                           : 0.0;
      char fill[16];
      const int shade = static_cast<int>(std::lround(255 - 150 * p));
      std::snprintf(fill, sizeof fill, "#%02x%02xff", shade, shade);
      o << "<rect x=\"" << left + (x - 1) * cpx << "\" y=\"" << top + (y - 1) * cpx << "\" width=\""
        << cpx << "\" height=\"" << cpx << "\" fill=\"" << fill << "\"/>\n";
    }
  o << "</g>\n";
  // The cell grid, its columns numbered along the top and its rows down the left (every cell,
  // or every fifth on a large grid), as the game's cells (x, y) count them.
  const int every = n <= 20 ? 1 : 5;
  o << "<g id=\"grid\" stroke=\"#9aa\" stroke-width=\"0.6\">\n";
  for (int k = 0; k <= n; ++k) {
    o << "<line x1=\"" << left + k * cpx << "\" y1=\"" << top << "\" x2=\"" << left + k * cpx
      << "\" y2=\"" << top + map << "\"/><line x1=\"" << left << "\" y1=\"" << top + k * cpx
      << "\" x2=\"" << left + map << "\" y2=\"" << top + k * cpx << "\"/>\n";
  }
  o << "</g>\n<g id=\"cell-numbers\" fill=\"#666\" font-size=\"10\">\n";
  for (int k = 1; k <= n; ++k) {
    if (k != 1 && k % every != 0) continue;
    o << "<text x=\"" << left + (k - 0.5) * cpx << "\" y=\"" << top - 4
      << "\" text-anchor=\"middle\">" << k << "</text><text x=\"" << left - 4 << "\" y=\""
      << top + (k - 0.5) * cpx + 3.5 << "\" text-anchor=\"end\">" << k << "</text>\n";
  }
  o << "</g>\n";
  o << "<text x=\"" << left + map << "\" y=\"" << top - 18
    << "\" text-anchor=\"end\" fill=\"#555\" font-size=\"11\">cells (x east, y south) of " << t.cell
    << " m; north up</text>\n";
  // Pursuers: the track flown, a hollow square where it started, a dot where it ended.
  for (std::size_t k = 0; k < pursuers; ++k) {
    const std::string c = report::vehicle_colour(k);
    o << "<polyline id=\"track" << k + 1 << "\" fill=\"none\" stroke=\"" << c
      << "\" stroke-width=\"2\" points=\"";
    for (const Eigen::Vector2d& p : t.tracks[k]) o << px(p) << " ";
    o << "\"/>\n";
    if (t.tracks[k].empty()) continue;
    const Eigen::Vector2d start = page(t.tracks[k].front()), end = page(t.tracks[k].back());
    o << "<rect class=\"start\" x=\"" << start.x() - 5 << "\" y=\"" << start.y() - 5
      << "\" width=\"10\" height=\"10\" fill=\"white\" stroke=\"" << c
      << "\" stroke-width=\"2\"/>\n<circle class=\"end\" cx=\"" << end.x() << "\" cy=\"" << end.y()
      << "\" r=\"5\" fill=\"" << c << "\"/>\n";
  }
  // The evader: its cell at each step, dashed; a hollow diamond where it started, a square where
  // it was last.
  o << "<polyline id=\"evader\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\" "
       "stroke-dasharray=\"4,3\" points=\"";
  for (const Cell c : t.evader) o << px(centre(c)) << " ";
  o << "\"/>\n";
  if (!t.evader.empty()) {
    const Eigen::Vector2d start = page(centre(t.evader.front()));
    const Eigen::Vector2d end = page(centre(t.evader.back()));
    o << "<polygon class=\"start\" points=\"" << start.x() << ',' << start.y() - 7 << ' '
      << start.x() + 7 << ',' << start.y() << ' ' << start.x() << ',' << start.y() + 7 << ' '
      << start.x() - 7 << ',' << start.y() << "\" fill=\"white\" stroke=\"black\" "
      << "stroke-width=\"1.5\"/>\n<rect class=\"end\" x=\"" << end.x() - 5 << "\" y=\""
      << end.y() - 5 << "\" width=\"10\" height=\"10\" fill=\"black\"/>\n";
  }
  // The capture: a star on the evader's cell, labelled, the label kept on the page.
  if (r.phase == FlightPhase::kCaptured) {
    const Eigen::Vector2d at = page(centre(r.evader));
    o << "<polygon id=\"capture\" points=\"" << star(at.x(), at.y(), 11)
      << "\" fill=\"#ffd400\" stroke=\"black\" stroke-width=\"1.2\"/>\n";
    std::snprintf(b, sizeof b, "captured at step %d", r.step);
    const double text_w = 0.62 * 11 * static_cast<double>(std::strlen(b));
    const double lx = std::clamp(at.x() + 14, left + 2, left + map - text_w - 2);
    const double ly = std::clamp(at.y() - 12, top + 12, top + map - 4);
    o << "<text id=\"capture-label\" x=\"" << lx << "\" y=\"" << ly
      << "\" font-size=\"11\" stroke=\"white\" stroke-width=\"2.5\" paint-order=\"stroke\">" << b
      << "</text>\n";
  }
  // The legend: one line per pursuer and for the evader, then the symbols.
  double ly = legend_top;
  for (std::size_t k = 0; k < pursuers; ++k) {
    const std::string name = k < r.names.size() ? r.names[k] : "pursuer " + std::to_string(k + 1);
    std::string text = name;
    if (k < r.distance_m.size()) {
      std::snprintf(b, sizeof b, ": %.1f m flown", r.distance_m[k]);
      text += b;
    }
    if (r.captured_by == static_cast<int>(k)) text += ", captured the evader";
    o << "<g class=\"legend\"><line x1=\"" << left << "\" y1=\"" << ly - 4 << "\" x2=\""
      << left + 24 << "\" y2=\"" << ly - 4 << "\" stroke=\"" << report::vehicle_colour(k)
      << "\" stroke-width=\"2\"/><text x=\"" << left + 30 << "\" y=\"" << ly << "\">"
      << report::xml_escape(text) << "</text></g>\n";
    ly += 18;
  }
  std::snprintf(b, sizeof b, "evader: its cell at each step, last at (%d,%d)", r.evader.x,
                r.evader.y);
  o << "<g class=\"legend\"><line x1=\"" << left << "\" y1=\"" << ly - 4 << "\" x2=\"" << left + 24
    << "\" y2=\"" << ly - 4 << "\" stroke=\"black\" stroke-width=\"1.5\" "
    << "stroke-dasharray=\"4,3\"/><text x=\"" << left + 30 << "\" y=\"" << ly << "\">" << b
    << "</text></g>\n";
  ly += 20;
  o << "<g font-size=\"11\" fill=\"#444\"><rect x=\"" << left + 7 << "\" y=\"" << ly - 9
    << "\" width=\"10\" height=\"10\" fill=\"white\" stroke=\"#444\" stroke-width=\"2\"/>"
    << "<polygon points=\"" << left + 26 << ',' << ly - 11 << ' ' << left + 33 << ',' << ly - 4
    << ' ' << left + 26 << ',' << ly + 3 << ' ' << left + 19 << ',' << ly - 4
    << "\" fill=\"white\" stroke=\"black\" stroke-width=\"1.5\"/>"
    << "<text x=\"" << left + 40 << "\" y=\"" << ly << "\">start</text>"
    << "<circle cx=\"" << left + 90 << "\" cy=\"" << ly - 4 << "\" r=\"5\" fill=\"#444\"/>"
    << "<rect x=\"" << left + 99 << "\" y=\"" << ly - 9 << "\" width=\"10\" height=\"10\" "
    << "fill=\"black\"/><text x=\"" << left + 116 << "\" y=\"" << ly << "\">end</text>"
    << "<polygon points=\"" << star(left + 160, ly - 4, 8) << "\" fill=\"#ffd400\" "
    << "stroke=\"black\"/><text x=\"" << left + 172 << "\" y=\"" << ly << "\">capture</text>"
    << "<rect x=\"" << left + 232 << "\" y=\"" << ly - 10 << "\" width=\"12\" height=\"12\" "
    << "fill=\"#6969ff\"/><text x=\"" << left + 250 << "\" y=\"" << ly
    << "\">evader map at the end (bluer: likelier; white: least likely)</text></g>\n";
  ly += 20;
  std::snprintf(b, sizeof b, "%dx%d cells of %.0f m; min separation %.1f m", n, n, t.cell,
                std::isfinite(r.min_separation_m) ? r.min_separation_m : 0.0);
  o << "<text x=\"" << left << "\" y=\"" << ly << "\" font-size=\"11\" fill=\"#555\">" << b
    << "</text>\n";
  o << "</svg>\n";
  if (const Result<> written = report::write_svg_file(path, o.str()); !written)
    throw std::runtime_error(written.error().text());
}

}  // namespace fms::peg
