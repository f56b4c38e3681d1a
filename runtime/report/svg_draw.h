// Small pieces every SVG picture needs: the one number formatter of the reports, text escaping,
// axis numbers, "nice" tick steps, the vehicles' colours, the document's head and its atomic
// write, and a label placer that keeps labels apart and on the canvas. The flight picture
// (report/svg.cpp) and the flown game's picture (peg/flight_svg.cpp) draw with them.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "result/result.h"

namespace fms::report {

// The reports' number formatter: `decimals` decimals (0..9), and a value that prints as zero
// prints without a sign ("0.00", never "-0.00"); "?" for a value that is not finite. Every
// number a report prints goes through it (or axis_label, which uses it).
std::string fixed(double value, int decimals);

// Text for an SVG/XML text node or attribute: & < > " ' escaped.
std::string xml_escape(std::string_view text);

// An axis number: at most `decimals` decimals, trailing zeros dropped, and never "-0".
std::string axis_label(double value, int decimals = 1);
// A coordinate or length in an SVG attribute: a tenth of a pixel is enough (axis_label(v, 1)).
std::string svg_number(double value);

// The start of an SVG document `width` x `height` px (sans-serif, 12 px): the <svg> element, the
// <title> when one is given (escaped), and a white background.
std::string svg_open(double width, double height, std::string_view title = {});
// Writes a whole document to `path` through a temporary file renamed over it, so that a
// reader never sees half a picture; "-" is standard output (io::write_file). An I/O error
// "cannot write PATH: REASON" if it cannot.
Result<> write_svg_file(const std::string& path, std::string_view svg);

// The smallest of 1, 2, 5 x 10^k that is >= at_least (> 0); 1 for anything not positive.
double nice_step(double at_least);
// A time step for ticks: 1, 2, 5, 10, 15, 20, 30 s, 1, 2, 5, 10, 15, 30 min, 1 h, ...: the
// smallest that is >= at_least seconds.
double nice_time_step(double at_least);

// Vehicle i's colour: eight fixed ones, then hues spread around the wheel. None is red: red
// (kFailColour) marks what did not finish and failsafes.
std::string vehicle_colour(std::size_t i);
inline constexpr const char* kFailColour = "#e00000";

// An axis-aligned box in page coordinates (y down).
struct LabelBox {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
  bool overlaps(const LabelBox& o) const;
  bool inside(const LabelBox& outer) const;
};

// The box a line of text takes at a font size (an estimate for sans-serif: 0.62 em per
// character, UTF-8 counted in characters), its left edge at x and its baseline at y.
LabelBox text_box(double x, double baseline_y, std::string_view text, double font_px);
// Where to put the text so it fills `box` as text_box drew it: the left edge and the baseline.
double text_x(const LabelBox& box);
double text_baseline(const LabelBox& box, double font_px);

// Greedy label placement: each label takes the first of its candidate boxes, nearest its
// anchor first, that lies inside the canvas (a candidate past an edge is first moved inside)
// and overlaps no label placed before and no reserved area. A label with no room is left out.
class LabelPlacer {
 public:
  explicit LabelPlacer(LabelBox canvas) : canvas_(canvas) {}
  // An area labels must keep clear of (a marker, a legend).
  void reserve(const LabelBox& box) { reserved_.push_back(box); }
  // A box for `text` near the point (x, y): rings of eight directions at growing distances.
  std::optional<LabelBox> place(double x, double y, std::string_view text, double font_px);
  // The first free box among the candidates, in order (moved inside the canvas first).
  std::optional<LabelBox> place_first(const std::vector<LabelBox>& candidates);
  const std::vector<LabelBox>& placed() const { return placed_; }
  const LabelBox& canvas() const { return canvas_; }
  std::size_t left_out() const { return left_out_; }

 private:
  bool free(const LabelBox& b) const;
  LabelBox canvas_;
  std::vector<LabelBox> reserved_, placed_;
  std::size_t left_out_ = 0;
};

}  // namespace fms::report
