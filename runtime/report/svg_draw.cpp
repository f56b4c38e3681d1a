#include "report/svg_draw.h"

#include "io/write_file.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace fms::report {

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string fixed(double value, int decimals) {
  decimals = std::clamp(decimals, 0, 9);
  if (!std::isfinite(value)) return "?";
  char buf[352];  // DBL_MAX in %.9f
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  // Anything that prints as zero is zero, without a sign: the test is on the printed digits,
  // so that a value just under half a unit in the last place cannot slip through as "-0.0".
  if (buf[0] == '-' && std::strspn(buf + 1, "0.") == std::strlen(buf + 1))
    std::memmove(buf, buf + 1, std::strlen(buf));
  return buf;
}

std::string axis_label(double value, int decimals) {
  std::string s = fixed(value, decimals);
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  return s;
}

std::string svg_number(double value) {
  return axis_label(value, 1);
}

std::string svg_open(double width, double height, std::string_view title) {
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + svg_number(width) +
                  "\" height=\"" + svg_number(height) + "\" viewBox=\"0 0 " + svg_number(width) +
                  " " + svg_number(height) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  if (!title.empty()) s += "<title>" + xml_escape(title) + "</title>\n";
  return s + "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

Result<> write_svg_file(const std::string& path, std::string_view svg) {
  return io::write_file(path, svg);
}

double nice_step(double at_least) {
  if (!(at_least > 0) || !std::isfinite(at_least)) return 1.0;
  const double decade = std::pow(10.0, std::floor(std::log10(at_least)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    // A little slack: 2.0000000001 is a 2, not a 5.
    if (m * decade >= at_least * (1 - 1e-9)) return m * decade;
  }
  return 10.0 * decade;
}

double nice_time_step(double at_least) {
  if (!(at_least > 1.0)) return nice_step(at_least);
  static constexpr std::array<double, 14> kSteps = {1,  2,   5,   10,  15,  20,   30,
                                                    60, 120, 300, 600, 900, 1800, 3600};
  for (double s : kSteps)
    if (s >= at_least * (1 - 1e-9)) return s;
  return 3600.0 * nice_step(at_least / 3600.0);
}

std::string vehicle_colour(std::size_t i) {
  static constexpr std::array<const char*, 8> kFixed = {"#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e",
                                                        "#8c564b", "#17becf", "#e377c2", "#7f7f7f"};
  if (i < kFixed.size()) return kFixed[i];
  // Golden-angle hues in [40, 320] degrees: well away from red at 0.
  const double hue = 40.0 + std::fmod(static_cast<double>(i - kFixed.size()) * 137.508, 280.0);
  const double s = 0.65, l = 0.42;
  const double c = (1 - std::fabs(2 * l - 1)) * s;
  const double hp = hue / 60.0;
  const double x = c * (1 - std::fabs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1)
    r = c, g = x;
  else if (hp < 2)
    r = x, g = c;
  else if (hp < 3)
    g = c, b = x;
  else if (hp < 4)
    g = x, b = c;
  else if (hp < 5)
    r = x, b = c;
  else
    r = c, b = x;
  const double m = l - c / 2;
  auto byte = [&](double v) {
    return static_cast<int>(std::lround(255 * std::clamp(v + m, 0.0, 1.0)));
  };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(r), byte(g), byte(b));
  return buf;
}

bool LabelBox::overlaps(const LabelBox& o) const {
  return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
}

bool LabelBox::inside(const LabelBox& outer) const {
  return x0 >= outer.x0 && x1 <= outer.x1 && y0 >= outer.y0 && y1 <= outer.y1;
}

namespace {

constexpr double kEmPerChar = 0.62;
constexpr double kAscent = 0.8, kDescent = 0.25;  // of the font size, around the baseline
constexpr double kPadPx = 1.0;

std::size_t characters(std::string_view text) {
  // UTF-8: count every byte that does not continue a character.
  return static_cast<std::size_t>(std::count_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  }));
}

}  // namespace

LabelBox text_box(double x, double baseline_y, std::string_view text, double font_px) {
  const double w = static_cast<double>(characters(text)) * kEmPerChar * font_px;
  return {x - kPadPx, baseline_y - kAscent * font_px - kPadPx, x + w + kPadPx,
          baseline_y + kDescent * font_px + kPadPx};
}

double text_x(const LabelBox& box) {
  return box.x0 + kPadPx;
}

double text_baseline(const LabelBox& box, double font_px) {
  return box.y1 - kDescent * font_px - kPadPx;
}

bool LabelPlacer::free(const LabelBox& b) const {
  const auto hit = [&](const LabelBox& o) { return b.overlaps(o); };
  return std::none_of(placed_.begin(), placed_.end(), hit) &&
         std::none_of(reserved_.begin(), reserved_.end(), hit);
}

std::optional<LabelBox> LabelPlacer::place_first(const std::vector<LabelBox>& candidates) {
  for (LabelBox b : candidates) {
    const double w = b.width(), h = b.height();
    if (w > canvas_.width() || h > canvas_.height()) continue;
    // Past an edge: moved back inside, so a label near the border still sits by its anchor.
    const double dx = b.x0 < canvas_.x0   ? canvas_.x0 - b.x0
                      : b.x1 > canvas_.x1 ? canvas_.x1 - b.x1
                                          : 0;
    const double dy = b.y0 < canvas_.y0   ? canvas_.y0 - b.y0
                      : b.y1 > canvas_.y1 ? canvas_.y1 - b.y1
                                          : 0;
    b = {b.x0 + dx, b.y0 + dy, b.x1 + dx, b.y1 + dy};
    if (!free(b)) continue;
    placed_.push_back(b);
    return b;
  }
  ++left_out_;
  return std::nullopt;
}

std::optional<LabelBox> LabelPlacer::place(double x, double y, std::string_view text,
                                           double font_px) {
  const LabelBox shape = text_box(0, 0, text, font_px);
  const double w = shape.width(), h = shape.height();
  std::vector<LabelBox> candidates;
  for (double r : {5.0, 12.0, 22.0, 36.0, 54.0, 78.0, 105.0}) {
    const double d = 0.7 * r;
    candidates.push_back({x + d, y - d - h, x + d + w, y - d});      // north-east
    candidates.push_back({x + d, y + d, x + d + w, y + d + h});      // south-east
    candidates.push_back({x - d - w, y - d - h, x - d, y - d});      // north-west
    candidates.push_back({x - d - w, y + d, x - d, y + d + h});      // south-west
    candidates.push_back({x + r, y - h / 2, x + r + w, y + h / 2});  // east
    candidates.push_back({x - r - w, y - h / 2, x - r, y + h / 2});  // west
    candidates.push_back({x - w / 2, y - r - h, x + w / 2, y - r});  // north
    candidates.push_back({x - w / 2, y + r, x + w / 2, y + r + h});  // south
  }
  return place_first(candidates);
}

}  // namespace fms::report
