// The flight's pictures and exports on hand-made records: the SVG shows the geofence, the
// failsafe with its reason, time and heading ticks, a legend colour per vehicle, item numbers
// of imported missions, and labels that neither overlap nor leave the picture; the GeoJSON and
// KML put the track where the profile's (or the imported file's) home says, lon before lat.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "compiler/exchange/geodetic.h"
#include "host/host.h"
#include "report/geodetic.h"
#include "report/report.h"
#include "report/svg_draw.h"
#include "support/tracker_doubles.h"

namespace fms::report {
namespace {

using std::numbers::pi;

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string unescape(std::string s) {
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"&lt;", "<"},
                                 {"&gt;", ">"},
                                 {"&quot;", "\""},
                                 {"&apos;", "'"},
                                 {"&amp;", "&"}}) {
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + 1))
      s.replace(at, from.size(), to);
  }
  return s;
}

// ---- the pieces ----

TEST(SvgDraw, AxisLabelsNeverSayMinusZero) {
  EXPECT_EQ(axis_label(-0.0), "0");
  EXPECT_EQ(axis_label(-0.04, 1), "0");
  EXPECT_EQ(axis_label(-1e-15, 1), "0");
  EXPECT_EQ(axis_label(0.0), "0");
  EXPECT_EQ(axis_label(-10.0), "-10");
  EXPECT_EQ(axis_label(2.5), "2.5");
  EXPECT_EQ(axis_label(2.50001, 1), "2.5");
  EXPECT_EQ(axis_label(120.0, 0), "120");
  EXPECT_EQ(nice_step(7.0), 10.0);
  EXPECT_EQ(nice_step(0.3), 0.5);
  EXPECT_EQ(nice_step(2.0), 2.0);
  EXPECT_EQ(nice_time_step(8.1), 10.0);
  EXPECT_EQ(nice_time_step(40.0), 60.0);
  EXPECT_EQ(nice_time_step(0.4), 0.5);
  EXPECT_EQ(xml_escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
}

// The reports' one number formatter: a value that prints as zero has no sign, at any number of
// decimals; others print as %.*f does.
TEST(SvgDraw, FixedNeverSaysMinusZero) {
  EXPECT_EQ(fixed(-0.0, 1), "0.0");
  EXPECT_EQ(fixed(-0.0022, 2), "0.00");
  EXPECT_EQ(fixed(-0.004999, 2), "0.00");
  EXPECT_EQ(fixed(-0.4, 0), "0");
  EXPECT_EQ(fixed(-0.005001, 2), "-0.01");
  EXPECT_EQ(fixed(-1.25, 1), "-1.2");
  EXPECT_EQ(fixed(12.5, 3), "12.500");
  EXPECT_EQ(fixed(std::nan(""), 1), "?");
  EXPECT_EQ(svg_number(-0.04), "0");
  EXPECT_EQ(svg_number(34.0), "34");
}

// The document's head, and the write that leaves no half picture: a directory that does not
// exist is named with the reason.
TEST(SvgDraw, TheHeadAndTheWriteAreTheReportsOwn) {
  EXPECT_EQ(svg_open(660, 1016),
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"660\" height=\"1016\" viewBox=\"0 0 "
            "660 1016\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" "
            "height=\"100%\" fill=\"white\"/>\n");
  EXPECT_NE(svg_open(10, 10, "a 'b' & c").find("<title>a &apos;b&apos; &amp; c</title>\n<rect"),
            std::string::npos);
  const fms::Result<> w = write_svg_file("/nonexistent-dir/x.svg", "<svg/>");
  ASSERT_FALSE(w) << "wrote into a directory that does not exist";
  EXPECT_TRUE(w.error().io());
  EXPECT_EQ(w.error().text(), "cannot write /nonexistent-dir/x.svg: No such file or directory");
}

TEST(SvgDraw, EveryVehicleHasItsOwnColourAndNoneIsTheFailureRed) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < 40; ++i) {
    const std::string c = vehicle_colour(i);
    ASSERT_EQ(c.size(), 7u) << c;
    EXPECT_TRUE(seen.insert(c).second) << "vehicle " << i << " repeats " << c;
    // Far from red: not a colour whose red channel dominates both others by far.
    const int r = std::stoi(c.substr(1, 2), nullptr, 16),
              g = std::stoi(c.substr(3, 2), nullptr, 16),
              b = std::stoi(c.substr(5, 2), nullptr, 16);
    EXPECT_FALSE(r > 150 && g < 90 && b < 90) << "vehicle " << i << " is red: " << c;
  }
  EXPECT_EQ(seen.count(kFailColour), 0u);
}

void expect_apart_and_inside(const std::vector<LabelBox>& boxes, const LabelBox& canvas) {
  for (std::size_t a = 0; a < boxes.size(); ++a) {
    EXPECT_TRUE(boxes[a].inside(canvas)) << "label " << a << " leaves the canvas";
    for (std::size_t b = a + 1; b < boxes.size(); ++b)
      EXPECT_FALSE(boxes[a].overlaps(boxes[b])) << "labels " << a << " and " << b << " overlap";
  }
}

TEST(LabelPlacer, LabelsNeverOverlapLeaveTheCanvasOrCoverAReservedArea) {
  const LabelBox canvas{10, 20, 410, 320};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(0, 420), y(10, 330);  // anchors also off the edges
  LabelPlacer placer(canvas);
  const LabelBox legend{300, 280, 410, 320};
  placer.reserve(legend);
  const int n = 400;
  for (int k = 0; k < n; ++k) placer.place(x(rng), y(rng), "L" + std::to_string(k) + " FlyTo", 10);
  const std::vector<LabelBox>& placed = placer.placed();
  // Crowded: many fit, some do not, and those are counted.
  EXPECT_GT(placed.size(), 60u);
  EXPECT_GT(placer.left_out(), 0u);
  EXPECT_EQ(placed.size() + placer.left_out(), static_cast<std::size_t>(n));
  expect_apart_and_inside(placed, canvas);
  for (const LabelBox& b : placed) EXPECT_FALSE(b.overlaps(legend));
}

TEST(LabelPlacer, ASparseLabelSitsBesideItsAnchorAndIsPulledInsideAtTheEdge) {
  const LabelBox canvas{0, 0, 600, 400};
  LabelPlacer placer(canvas);
  const auto a = placer.place(100, 100, "L3 Hover", 10);
  ASSERT_TRUE(a);
  EXPECT_LT(std::hypot(a->x0 - 100, a->y1 - 100), 12.0);
  // Two labels at one anchor: the second goes elsewhere, not on top of the first.
  const auto b = placer.place(100, 100, "L4 Hover", 10);
  ASSERT_TRUE(b);
  EXPECT_FALSE(a->overlaps(*b));
  // An anchor on the right edge: the label stays on the canvas, next to it.
  const auto c = placer.place(600, 200, "failsafe: geofence breach", 10);
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->inside(canvas));
  EXPECT_GT(c->x1, 560);
  // Text wider than the canvas has no place.
  EXPECT_FALSE(placer.place(300, 300, std::string(200, 'x'), 10));
  EXPECT_EQ(placer.left_out(), 1u);
}

// ---- hand-made flights ----

// A host whose vehicles hold the hover trim wherever they are put (they join the world on the
// first step; the recorder asks the host where a vehicle is when its failsafe comes).
host::HostConfig trim_host() {
  host::HostConfig c;
  c.make_tracker = [](std::size_t, std::size_t) { return std::make_unique<test::TrimTracker>(3); };
  return c;
}

bytecode::Program long_hover() {
  bytecode::Program p;
  p.source_name = "hover.vcl";
  bytecode::Instruction h;
  h.op = bytecode::Opcode::kHover;
  h.frame = bytecode::Frame::kRel;
  h.duration = 100;
  h.line = 1;
  p.code.push_back(h);
  return p;
}

struct Flight {
  host::VehicleHost host{trim_host()};
  FlightRecorder recorder;
  tracker::TrackerOutput out;
  nlohmann::json summary;
  RunInfo run;

  // Vehicle `i` named `name`, standing at `at` (where its failsafe, if any, is recorded).
  void add(const std::string& name, const Eigen::Vector3d& at) {
    host::VehicleSpec s;
    s.name = name;
    s.program = long_hover();
    model::State x = model::trim_hover({}, 0.0)->x;
    x[model::kX] = at.x();
    x[model::kY] = at.y();
    x[model::kZ] = at.z();
    s.initial = x;
    host.add_vehicle(std::move(s)).value();
  }
  void tick(std::size_t vehicle, double t, const Eigen::Vector3d& p, double psi) {
    model::State x = model::State::Zero();
    x[model::kX] = p.x();
    x[model::kY] = p.y();
    x[model::kZ] = p.z();
    x[model::kPsi] = psi;
    const tracker::ReferencePoint ref{p.x(), p.y(), p.z(), psi};
    out.input.setZero();
    host::TickSample s;
    s.t_s = t;
    s.vehicle = vehicle;
    s.truth = &x;
    s.observed = &x;
    s.input = &out.input;
    s.reference = &ref;
    s.output = &out;
    recorder.on_tick(s);
  }
  void mode(std::size_t vehicle, std::uint32_t line, const std::string& command, double t0,
            double t1, const Eigen::Vector3d& goal,
            vm::EventKind end = vm::EventKind::kModeFinished, const std::string& source = {}) {
    vm::Event e;
    e.kind = vm::EventKind::kModeStarted;
    e.t = t0;
    e.line = line;
    e.command = command;
    e.goal = goal;
    e.source = source;
    recorder.on_event(host, vehicle, e);
    if (t1 < 0) return;
    e.kind = end;
    e.t = t1;
    recorder.on_event(host, vehicle, e);
  }
  void failsafe(std::size_t vehicle, double t, std::uint32_t line, const std::string& why) {
    vm::Event e;
    e.kind = vm::EventKind::kFailsafe;
    e.t = t;
    e.line = line;
    e.message = why;
    recorder.on_event(host, vehicle, e);
  }
};

const char* const kBreach = "geofence breach at (59.8, 50.3)";

// Vehicle 0 (survey.vcl) takes off at the origin, flies 60 m north, then east until it breaches
// the fence and the failsafe stops it at (60, 50); vehicle 1 (east.vcl) flies 40 m east at
// (-5, y), nose east, and finishes. 50 ticks a second, 40 s.
void fly_two(Flight& f) {
  f.add("survey.vcl", {60, 50, -10});
  f.add("east.vcl", {-5, 40, -8});
  f.host.step();  // both join the world where they stand
  for (int k = 0; k <= 2000; ++k) {
    const double t = 0.02 * k;
    const Eigen::Vector3d p0 = t < 20 ? Eigen::Vector3d(3 * t, 0, -10)
                                      : Eigen::Vector3d(60, std::min(50.0, 2.5 * (t - 20)), -10);
    f.tick(0, t, p0, t < 20 ? 0.0 : pi / 2);
    f.tick(1, t, {-5, t, -8}, pi / 2);
  }
  f.mode(0, 3, "TakeoffTo", 0, 0.5, {0, 0, -10});
  f.mode(0, 4, "FlyTo", 0.5, 20, {60, 0, -10});
  f.mode(0, 5, "FlyTo", 20, 40, {60, 55, -10}, vm::EventKind::kModeFailed);
  f.failsafe(0, 35, 5, kBreach);
  f.mode(1, 2, "FlyTo", 0, 40, {-5, 40, -8});
  f.summary = {{"completed", false},
               {"flight_time_s", 40.0},
               {"vehicles",
                {{{"completed", false}, {"outcome", "failsafe"}, {"final", {{"landed", false}}}},
                 {{"completed", true}, {"final", {{"landed", true}}}}}}};
  f.run.finished = {false, true};
}

FlightContext fenced_context() {
  FlightContext c;
  c.has_profile = true;
  c.profile.geofence = {-10, 70, -10, 60};
  return c;
}

struct SvgLabel {
  LabelBox box;
  std::string text;
};

std::vector<SvgLabel> labels_of(const std::string& svg) {
  static const std::regex kLabel(
      "<text class=\"label\" x=\"([-0-9.]+)\" y=\"([-0-9.]+)\" font-size=\"([0-9.]+)\"[^>]*>"
      "([^<]*)</text>");
  std::vector<SvgLabel> out;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kLabel); it != std::sregex_iterator();
       ++it) {
    const std::string text = unescape((*it)[4]);
    // The file gives positions to 0.1 px: the box as drawn, less that rounding.
    LabelBox b = text_box(std::stod((*it)[1]), std::stod((*it)[2]), text, std::stod((*it)[3]));
    b = {b.x0 + 0.1, b.y0 + 0.1, b.x1 - 0.1, b.y1 - 0.1};
    out.push_back({b, text});
  }
  return out;
}

bool has_label(const std::vector<SvgLabel>& labels, const std::string& text) {
  return std::any_of(labels.begin(), labels.end(),
                     [&](const SvgLabel& l) { return l.text == text; });
}

// The panels the labels must stay in: the top view and the altitude plot (svg.cpp's layout).
const LabelBox kTopView{50, 50, 610, 610}, kAltitude{50, 660, 610, 880};

void expect_labels_apart_and_on_their_panels(const std::vector<SvgLabel>& labels) {
  for (std::size_t a = 0; a < labels.size(); ++a) {
    const LabelBox& b = labels[a].box;
    EXPECT_TRUE(b.inside(kTopView) || b.inside(kAltitude))
        << "'" << labels[a].text << "' leaves its panel";
    for (std::size_t c = a + 1; c < labels.size(); ++c)
      EXPECT_FALSE(b.overlaps(labels[c].box))
          << "'" << labels[a].text << "' overlaps '" << labels[c].text << "'";
  }
}

TEST(FlightSvg, ShowsTheFenceTheFailsafeTicksAndALegendPerVehicle) {
  Flight f;
  fly_two(f);
  const std::string path = ::testing::TempDir() + "picture_two.svg";
  ASSERT_TRUE(write_svg(path, f.recorder, f.summary, f.run, fenced_context()));
  const std::string svg = read(path);
  ASSERT_NE(svg.find("</svg>"), std::string::npos);

  // The fence: a rectangle 70 m east-west by 80 m north-south, on one scale.
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(svg, m, std::regex("<polygon id=\"geofence\"[^>]*points=\"([^\"]+)\"")));
  std::vector<double> v;
  std::istringstream points(std::regex_replace(std::string(m[1]), std::regex(","), " "));
  for (double d; points >> d;) v.push_back(d);
  ASSERT_EQ(v.size(), 8u);
  const double w = v[2] - v[0], h = v[5] - v[3];
  EXPECT_GT(w, 100);
  EXPECT_NEAR(w / h, 70.0 / 80.0, 0.01);
  EXPECT_NE(svg.find("id=\"outside-fence\""), std::string::npos);

  const std::vector<SvgLabel> labels = labels_of(svg);
  // The failsafe: its cross, its label with the reason on the map, the time on the altitude
  // plot, and the legend line of its vehicle.
  EXPECT_TRUE(has_label(labels, std::string("failsafe: ") + kBreach));
  EXPECT_NE(svg.find("class=\"failsafe-time\""), std::string::npos);

  // Time ticks every 5 s (40 s / 8) along both tracks: labelled on the map, on the time axis.
  int time_labels = 0;
  for (const SvgLabel& l : labels) time_labels += std::regex_match(l.text, std::regex("[0-9]+ s"));
  EXPECT_GE(time_labels, 8);
  EXPECT_TRUE(has_label(labels, "10 s"));
  for (const char* t : {">0</text>", ">5</text>", ">20</text>", ">40</text>"})
    EXPECT_NE(svg.find(t), std::string::npos) << t;

  // Heading ticks: arrowheads (tip, then the base's two corners). Vehicle 1 flies nose east, so
  // its point right (+x on the page); vehicle 0 starts nose north: up the page (-y).
  std::vector<std::string> groups;
  const std::regex kHeading("<g class=\"heading\"[^>]*>(.*?)</g>");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kHeading);
       it != std::sregex_iterator(); ++it)
    groups.push_back((*it)[1]);
  ASSERT_EQ(groups.size(), 2u);
  const auto first_arrow = [&](const std::string& g) {
    std::smatch a;
    EXPECT_TRUE(std::regex_search(g, a,
                                  std::regex("<polygon points=\"([-0-9.]+),([-0-9.]+) "
                                             "([-0-9.]+),([-0-9.]+) ([-0-9.]+),([-0-9.]+)\"")));
    if (a.size() < 7) return Eigen::Vector2d(0, 0);
    const Eigen::Vector2d tip(std::stod(a[1]), std::stod(a[2]));
    const Eigen::Vector2d base(0.5 * (std::stod(a[3]) + std::stod(a[5])),
                               0.5 * (std::stod(a[4]) + std::stod(a[6])));
    return Eigen::Vector2d((tip - base).normalized());
  };
  EXPECT_NEAR(first_arrow(groups[1]).x(), 1.0, 0.02);
  EXPECT_NEAR(first_arrow(groups[0]).y(), -1.0, 0.02);
  // Every half time step (2.5 s) at most along 110 m of track: not a crowd of them.
  const std::regex kPolygon("<polygon");
  const auto arrows = std::distance(
      std::sregex_iterator(groups[0].begin(), groups[0].end(), kPolygon), std::sregex_iterator());
  EXPECT_GE(arrows, 10);
  EXPECT_LE(arrows, 20);

  // One legend entry per vehicle, each in its own colour, none the "not finished" red; the
  // failsafe's reason in full (wrapped over lines).
  const std::regex kLegend("<g class=\"legend\">(.*?)</g>");
  const std::regex kText("<text[^>]*>([^<]*)</text>");
  std::vector<std::pair<std::string, std::string>> legend;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), kLegend);
       it != std::sregex_iterator(); ++it) {
    const std::string g = (*it)[1];
    std::smatch colour;
    EXPECT_TRUE(std::regex_search(g, colour, std::regex("stroke=\"(#[0-9a-f]{6})\"")));
    std::string text;
    for (auto t = std::sregex_iterator(g.begin(), g.end(), kText); t != std::sregex_iterator(); ++t)
      text += (text.empty() ? "" : " ") + unescape((*t)[1]);
    legend.emplace_back(colour[1], text);
  }
  ASSERT_EQ(legend.size(), 2u);
  EXPECT_NE(legend[0].first, legend[1].first);
  for (const auto& [colour, text] : legend) EXPECT_NE(colour, kFailColour) << text;
  EXPECT_EQ(legend[0].second,
            std::string("survey.vcl \xE2\x80\x94 failsafe at 35.0 s (L5): ") + kBreach);
  EXPECT_EQ(legend[1].second, "east.vcl \xE2\x80\x94 finished");
  // The mode that failed is filled red; the mode goals carry their lines.
  EXPECT_NE(svg.find(std::string("r=\"4\" fill=\"") + kFailColour), std::string::npos);
  EXPECT_TRUE(has_label(labels, "L4 FlyTo"));
  EXPECT_TRUE(has_label(labels, "L5 FlyTo"));
  EXPECT_TRUE(has_label(labels, "L2 FlyTo"));

  // No "-0" anywhere in a text, and every label apart from the others, on its panel.
  EXPECT_FALSE(std::regex_search(svg, std::regex(">-0(\\.0*)?[ <]")));
  expect_labels_apart_and_on_their_panels(labels);
}

// Sixty goals in a 30 m square, one vehicle hovering over each in turn: far more labels than
// room. Those placed are apart and on the picture; the rest are counted in a note.
TEST(FlightSvg, CrowdedLabelsStayApartAndOnThePicture) {
  Flight f;
  f.add("crowd.vcl", {0, 0, -10});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 30);
  double t = 0;
  for (std::uint32_t k = 0; k < 60; ++k) {
    const Eigen::Vector3d goal(u(rng), u(rng), -10);
    for (int i = 0; i < 10; ++i, t += 0.1) f.tick(0, t, goal, 0.1 * k);
    f.mode(0, k + 1, k % 2 ? "FlyTo" : "Hover", t - 1, t, goal);
  }
  f.summary = {{"completed", true}, {"flight_time_s", t}};
  f.run.finished = {true};
  const std::string path = ::testing::TempDir() + "picture_crowd.svg";
  ASSERT_TRUE(write_svg(path, f.recorder, f.summary, f.run, fenced_context()));
  const std::string svg = read(path);
  const std::vector<SvgLabel> labels = labels_of(svg);
  EXPECT_GT(labels.size(), 30u);
  expect_labels_apart_and_on_their_panels(labels);
  EXPECT_TRUE(
      std::regex_search(svg, std::regex("[0-9]+ labels? left out where there was no room")));
}

// The title fits the picture, whatever the missions are called: long paths give way to the
// files' names, and many names to a count. (Bold text: about 0.68 em a character.)
TEST(FlightSvg, TheTitleFitsThePicture) {
  for (const std::vector<std::string>& names :
       {std::vector<std::string>{"/a/very/long/directory/of/missions/for/the/field/survey.vcl"},
        std::vector<std::string>{"/tmp/north_field_survey_morning.vcl",
                                 "/tmp/south_field_survey_afternoon.vcl", "/tmp/c.vcl"}}) {
    Flight f;
    for (const std::string& n : names) f.add(n, {0, 0, -10});
    for (std::size_t i = 0; i < names.size(); ++i) {
      f.tick(i, 0, {0, 0, -10}, 0);
      f.mode(i, 1, "Hover", 0, 1, {0, 0, -10});  // the recorder takes the name from the host
    }
    f.summary = {{"completed", false}, {"flight_time_s", 1234.5}};
    const std::string path = ::testing::TempDir() + "picture_title.svg";
    ASSERT_TRUE(write_svg(path, f.recorder, f.summary, f.run, fenced_context()));
    const std::string svg = read(path);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(svg, m, std::regex("font-weight=\"bold\">([^<]*)</text>")));
    const std::string title = unescape(m[1]);
    EXPECT_LE(50 + text_box(0, 0, title, 15).width() * 0.68 / 0.62, 660.0) << title;
    EXPECT_NE(title.find("NOT completed, 1234.5 s"), std::string::npos) << title;
    if (names.size() == 1) {
      EXPECT_NE(title.find("survey.vcl"), std::string::npos) << title;
    }
  }
}

// The title states the flight's verdict in the summary's word, as --json and the text summary
// say it: a deviated flight completed its mission but is not "completed" (it said so, from the
// summary's "completed" flag, while the legend said "deviated").
TEST(FlightSvg, TheTitleStatesTheSummarysOutcome) {
  for (const std::string outcome : {"deviated", "failsafe", "not finished", "completed"}) {
    Flight f;
    f.add("a.vcl", {0, 0, -10});
    f.tick(0, 0, {0, 0, -10}, 0);
    f.mode(0, 1, "Hover", 0, 1, {0, 0, -10});
    f.summary = {{"completed", outcome == "completed" || outcome == "deviated"},
                 {"outcome", outcome},
                 {"flight_time_s", 40.0},
                 {"vehicles", {{{"outcome", outcome}}}}};
    f.run.finished = {outcome != "not finished"};
    const std::string path = ::testing::TempDir() + "picture_verdict.svg";
    ASSERT_TRUE(write_svg(path, f.recorder, f.summary, f.run, fenced_context()));
    std::smatch m;
    const std::string svg = read(path);
    ASSERT_TRUE(std::regex_search(svg, m, std::regex("font-weight=\"bold\">([^<]*)</text>")));
    const std::string title = unescape(m[1]);
    EXPECT_NE(title.find("a.vcl \xE2\x80\x94 " + outcome + ", 40.0 s"), std::string::npos) << title;
    if (outcome != "completed") {
      EXPECT_EQ(title.find("completed"), std::string::npos) << title;
    }
  }
}

const char* const kDelftPlan = R"({
  "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
  "mission": {
    "version": 2, "firmwareType": 3, "vehicleType": 2, "cruiseSpeed": 5, "hoverSpeed": 3,
    "plannedHomePosition": [52.0, 4.37, 0],
    "items": [
      {"type": "SimpleItem", "autoContinue": true, "command": 22, "frame": 3,
       "params": [0, 0, 0, null, 52.0, 4.37, 10], "doJumpId": 1},
      {"type": "SimpleItem", "autoContinue": true, "command": 16, "frame": 3,
       "params": [0, 0, 0, null, 52.00018, 4.37, 10], "doJumpId": 2},
      {"type": "SimpleItem", "autoContinue": true, "command": 16, "frame": 3,
       "params": [0, 0, 0, null, 52.00018, 4.3703, 10], "doJumpId": 3},
      {"type": "SimpleItem", "autoContinue": true, "command": 21, "frame": 3,
       "params": [0, 0, 0, null, 52.00018, 4.3703, 0], "doJumpId": 4}
    ]
  }
})";

std::string write_plan() {
  const std::string path = ::testing::TempDir() + "delft.plan";
  std::ofstream(path, std::ios::binary) << kDelftPlan;
  return path;
}

TEST(MissionSource, AnImportedPlanKnowsItsItemsAndItsOwnHome) {
  const std::string plan = write_plan();
  const MissionSource m = describe_mission(plan, profile::VehicleProfile{});
  EXPECT_TRUE(m.imported);
  EXPECT_EQ(m.origin.lat_deg, 52.0);
  EXPECT_EQ(m.origin.lon_deg, 4.37);
  // The imported program's line table holds the items (the generated VCL's line 4 is item 2).
  EXPECT_EQ(m.line_label(2), "item 2");
  EXPECT_EQ(m.line_label(2, plan), "item 2");
  EXPECT_EQ(m.line_label(4, "fragment 1 at t=12 s"),
            "fragment 1 at t=12 s L4");  // a dynamic fragment's line is its own
  EXPECT_EQ(m.line_label(1, "<failsafe>"), "failsafe");
  EXPECT_EQ(m.line_label(9), "item 9");

  const std::string vcl = ::testing::TempDir() + "plain.vcl";
  std::ofstream(vcl) << "TakeoffTo (0, 0, -5) abs\nLand\n";
  profile::VehicleProfile p;
  p.home = {10.0, 20.0, 30.0};
  const MissionSource plain = describe_mission(vcl, p);
  EXPECT_FALSE(plain.imported);
  EXPECT_EQ(plain.origin.lat_deg, 10.0);
  EXPECT_EQ(plain.line_label(1), "L1");
}

TEST(FlightSvg, AnImportedMissionsWaypointsAreLabelledWithTheirItems) {
  const std::string plan = write_plan();
  Flight f;
  f.add(plan, {0, 0, -10});
  for (int k = 0; k <= 400; ++k) f.tick(0, 0.1 * k, {std::min(20.0, 0.5 * 0.1 * k), 0, -10}, 0);
  // As flown: the imported program's line table holds the items (1, 2), not the generated VCL's
  // lines (3, 4).
  f.mode(0, 1, "TakeoffTo", 0, 1, {0, 0, -10}, vm::EventKind::kModeFinished, plan);
  f.mode(0, 2, "FlyTo", 1, 40, {20.028, 0, -10}, vm::EventKind::kModeFinished, plan);
  f.summary = {{"completed", true}, {"flight_time_s", 40.0}};
  f.run.finished = {true};
  const FlightContext context = flight_context({plan}, profile::VehicleProfile{});
  const std::string path = ::testing::TempDir() + "picture_plan.svg";
  ASSERT_TRUE(write_svg(path, f.recorder, f.summary, f.run, context));
  const std::vector<SvgLabel> labels = labels_of(read(path));
  EXPECT_TRUE(has_label(labels, "item 1 TakeoffTo"));
  EXPECT_TRUE(has_label(labels, "item 2 FlyTo"));
  EXPECT_FALSE(has_label(labels, "L4 FlyTo"));

  // The export puts it in Delft, from the plan's home, not at the profile's (Zurich).
  const nlohmann::json j = flight_geojson(f.recorder, f.summary, context);
  const nlohmann::json& first = j["features"][0]["geometry"]["coordinates"][0];
  EXPECT_NEAR(first[0].get<double>(), 4.37, 1e-6);
  EXPECT_NEAR(first[1].get<double>(), 52.0, 1e-6);
  const nlohmann::json& wp = j["features"][2];
  EXPECT_EQ(wp["properties"]["item"], 2);
  EXPECT_EQ(wp["properties"]["line"], 2);
  // Item 2 of the plan at 52.00018 N, 4.37 E, 10 m up.
  EXPECT_NEAR(wp["geometry"]["coordinates"][1].get<double>(), 52.00018, 1e-6);
  EXPECT_NEAR(wp["geometry"]["coordinates"][0].get<double>(), 4.37, 1e-6);
  EXPECT_NEAR(wp["geometry"]["coordinates"][2].get<double>(), 10.0, 1e-6);
}

// ---- the exports ----

TEST(GeoFrame, AgreesWithMissionExchangesFrame) {
  const profile::Home home{47.397742, 8.545594, 488.0};
  const GeoFrame ours(home);
  const exchange::GeodeticFrame theirs(home);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(100, 0, -10), Eigen::Vector3d(0, 100, -10),
        Eigen::Vector3d(-3000, 4000, -120), Eigen::Vector3d(20000, -15000, 0)}) {
    const GeoPoint g = ours.to_geodetic(p);
    const exchange::LatLon e = theirs.to_geodetic(p.x(), p.y());
    EXPECT_NEAR(g.lat_deg, e.lat_deg, 1e-12) << p.transpose();
    EXPECT_NEAR(g.lon_deg, e.lon_deg, 1e-12) << p.transpose();
    EXPECT_DOUBLE_EQ(g.alt_m, home.alt_m - p.z());
    // And back: the point's local coordinates are where it came from.
    double x = 0, y = 0;
    theirs.to_local(g.lat_deg, g.lon_deg, x, y);
    EXPECT_NEAR(x, p.x(), 1e-6);
    EXPECT_NEAR(y, p.y(), 1e-6);
  }
}

TEST(GeoJson, TracksAndPointsInLonLatThroughTheHome) {
  Flight f;
  fly_two(f);
  const FlightContext context = fenced_context();
  const profile::Home& home = context.profile.home;
  const std::string path = ::testing::TempDir() + "flight.geojson";
  ASSERT_TRUE(write_geojson(path, f.recorder, f.summary, context));
  const nlohmann::json j = nlohmann::json::parse(read(path));
  EXPECT_EQ(j, flight_geojson(f.recorder, f.summary, context));
  EXPECT_EQ(j["type"], "FeatureCollection");
  const nlohmann::json& features = j["features"];
  // Vehicle 0: track, 3 goals, the failsafe, the end; vehicle 1: track, 1 goal, the end.
  ASSERT_EQ(features.size(), 9u);
  std::vector<std::string> kinds;
  for (const nlohmann::json& ft : features) {
    EXPECT_EQ(ft["type"], "Feature");
    kinds.push_back(ft["properties"]["kind"]);
    const std::string type = ft["geometry"]["type"];
    EXPECT_EQ(type, kinds.back() == "track" ? "LineString" : "Point");
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"track", "waypoint", "waypoint", "waypoint",
                                             "failsafe", "end", "track", "waypoint", "landed"}));

  // Vehicle 0 starts at the origin, home: [lon, lat, alt] in that order (RFC 7946).
  const nlohmann::json& track = features[0]["geometry"]["coordinates"];
  ASSERT_EQ(track[0].size(), 3u);
  EXPECT_NEAR(track[0][0].get<double>(), home.lon_deg, 1e-7);
  EXPECT_NEAR(track[0][1].get<double>(), home.lat_deg, 1e-7);
  EXPECT_NEAR(track[0][2].get<double>(), home.alt_m + 10, 1e-6);
  // At most 10 points a second over the 40 s, and one time per point.
  EXPECT_EQ(track.size(), 401u);
  EXPECT_EQ(features[0]["properties"]["times_s"].size(), track.size());
  EXPECT_DOUBLE_EQ(features[0]["properties"]["times_s"][10].get<double>(), 1.0);
  // 60 m north: the latitude grows by about 60 / 111 km, the longitude stays.
  const nlohmann::json& north = features[2]["geometry"]["coordinates"];
  EXPECT_NEAR(north[1].get<double>() - home.lat_deg, 60.0 / 111190.0, 2e-6);
  EXPECT_NEAR(north[0].get<double>(), home.lon_deg, 1e-7);
  // 55 m east of that: the longitude grows by 55 / (111 km cos(lat)).
  const nlohmann::json& east = features[3]["geometry"]["coordinates"];
  EXPECT_NEAR(east[0].get<double>() - home.lon_deg,
              55.0 / (111320.0 * std::cos(home.lat_deg * pi / 180)), 3e-6);

  const nlohmann::json& wp = features[2]["properties"];
  EXPECT_EQ(wp["name"], "L4 FlyTo");
  EXPECT_EQ(wp["line"], 4);
  EXPECT_EQ(wp["time_s"], 0.5);
  EXPECT_EQ(wp["status"], "done");
  EXPECT_EQ(wp["mission"], "survey.vcl");
  EXPECT_EQ(features[3]["properties"]["status"], "failed");
  const nlohmann::json& fs = features[4]["properties"];
  EXPECT_EQ(fs["reason"], kBreach);
  EXPECT_EQ(fs["time_s"], 35.0);
  EXPECT_EQ(fs["line"], 5);
  // The failsafe point is where the vehicle was: (60, 50).
  const GeoPoint at = GeoFrame(home).to_geodetic({60, 50, -10});
  EXPECT_NEAR(features[4]["geometry"]["coordinates"][0].get<double>(), at.lon_deg, 1e-6);
  EXPECT_NEAR(features[4]["geometry"]["coordinates"][1].get<double>(), at.lat_deg, 1e-6);
  EXPECT_EQ(features[6]["properties"]["name"], "east.vcl");
  EXPECT_EQ(features[8]["properties"]["time_s"], 40.0);

  const fms::Result<> w =
      write_geojson("/nonexistent-dir/x.geojson", f.recorder, f.summary, context);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().text(), "cannot write /nonexistent-dir/x.geojson: No such file or directory");
}

TEST(Kml, APlacemarkLineStringPerVehicleAtAbsoluteAltitudes) {
  Flight f;
  fly_two(f);
  const FlightContext context = fenced_context();
  const std::string kml = flight_kml(f.recorder, f.summary, context);
  EXPECT_EQ(kml.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml "
                      "xmlns=\"http://www.opengis.net/kml/2.2\">",
                      0),
            0u);
  const auto count = [&](const std::string& s) {
    std::size_t n = 0;
    for (std::size_t at = kml.find(s); at != std::string::npos; at = kml.find(s, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<LineString>"), 2u);
  EXPECT_EQ(count("<Placemark>"), 9u);
  EXPECT_EQ(count("<Folder>"), 2u);
  EXPECT_EQ(count("<altitudeMode>absolute</altitudeMode>"), 9u);
  // The first coordinate of the first track is the GeoJSON's, lon,lat,alt.
  const std::size_t at = kml.find("<coordinates>\n");
  ASSERT_NE(at, std::string::npos);
  std::istringstream first(kml.substr(at + 14, kml.find('\n', at + 14) - at - 14));
  double lon = 0, lat = 0, alt = 0;
  char c1 = 0, c2 = 0;
  first >> lon >> c1 >> lat >> c2 >> alt;
  EXPECT_NEAR(lon, context.profile.home.lon_deg, 1e-7);
  EXPECT_NEAR(lat, context.profile.home.lat_deg, 1e-7);
  EXPECT_NEAR(alt, context.profile.home.alt_m + 10, 1e-2);
  EXPECT_NE(kml.find(std::string("failsafe: ") + kBreach), std::string::npos);
}

}  // namespace
}  // namespace fms::report
