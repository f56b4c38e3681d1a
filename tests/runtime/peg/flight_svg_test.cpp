// The flown game's picture (peg::write_flight_svg) on a hand-made trace: the title, the cell
// grid and its numbers, start markers, the capture, and a legend for each pursuer and the
// evader.
#include <algorithm>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "peg/flight.h"

namespace fms::peg {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A 5x5 game of 10 m cells around the origin: two pursuers fly in from the west and the south,
// the evader moves two cells east, and pursuer 2 catches it at step 3.
FlightTrace trace() {
  FlightTrace t;
  t.grid = 5;
  t.cell = 10;
  t.tracks = {{{20, -20}, {10, -10}, {0, 0}}, {{-20, 20}, {-10, 10}, {0, 10}}};
  t.evader = {{2, 3}, {3, 3}, {4, 3}};
  t.final_map.assign(25, 0.01);
  t.final_map[2 * 5 + 3] = 0.9;
  return t;
}

FlightResult captured() {
  FlightResult r;
  r.phase = FlightPhase::kCaptured;
  r.step = 3;
  r.time_flown_s = 42.5;
  r.names = {"uav1", "uav2"};
  r.distance_m = {28.3, 31.6};
  r.evader = {4, 3};
  r.captured_by = 1;
  r.min_separation_m = 7.5;
  return r;
}

TEST(FlightSvg, TitleGridStartsCaptureAndALegendForEachPlayer) {
  const std::string path = ::testing::TempDir() + "peg_picture.svg";
  write_flight_svg(path, trace(), captured());
  const std::string svg = read(path);
  ASSERT_NE(svg.find("</svg>"), std::string::npos);
  // The title, visible, says how it ended.
  EXPECT_NE(svg.find("<text id=\"title\""), std::string::npos);
  EXPECT_NE(svg.find(">fms peg fly: captured at step 3, 42.5 s flown by uav2</text>"),
            std::string::npos);
  // The grid: 6 lines each way, and the columns and rows numbered 1..5.
  const std::size_t grid_at = svg.find("<g id=\"grid\"");
  ASSERT_NE(grid_at, std::string::npos);
  const std::string grid = svg.substr(grid_at, svg.find("</g>", grid_at) - grid_at);
  EXPECT_EQ(count(grid, "<line "), 12u);
  const std::size_t numbers_at = svg.find("<g id=\"cell-numbers\"");
  ASSERT_NE(numbers_at, std::string::npos);
  const std::string numbers = svg.substr(numbers_at, svg.find("</g>", numbers_at) - numbers_at);
  for (int k = 1; k <= 5; ++k) EXPECT_EQ(count(numbers, ">" + std::to_string(k) + "<"), 2u) << k;
  // A start marker for each pursuer and the evader, and where each ended.
  EXPECT_EQ(count(svg, "class=\"start\""), 3u);
  EXPECT_EQ(count(svg, "class=\"end\""), 3u);
  // The capture: a star on the evader's last cell, (4, 3): the cell's centre is 10 m east of the
  // middle one, on the middle row: x = 34 + 3.5 cells of 120 px, y = 60 + 2.5 cells.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      svg, m, std::regex("<polygon id=\"capture\" points=\"([-0-9.]+),([-0-9.]+)")));
  EXPECT_NEAR(std::stod(m[1]), 34 + 3.5 * 120, 0.2);
  EXPECT_NEAR(std::stod(m[2]), 60 + 2.5 * 120 - 11, 0.2);  // the star's top point
  EXPECT_NE(svg.find(">captured at step 3</text>"), std::string::npos);
  // A legend line for each pursuer, in its track's colour, and one for the evader.
  EXPECT_EQ(count(svg, "<g class=\"legend\">"), 3u);
  EXPECT_NE(svg.find(">uav1: 28.3 m flown</text>"), std::string::npos);
  EXPECT_NE(svg.find(">uav2: 31.6 m flown, captured the evader</text>"), std::string::npos);
  EXPECT_NE(svg.find(">evader: its cell at each step, last at (4,3)</text>"), std::string::npos);
  for (int k = 1; k <= 2; ++k) {
    ASSERT_TRUE(std::regex_search(
        svg, m,
        std::regex("id=\"track" + std::to_string(k) + "\" fill=\"none\" stroke=\"(#[0-9a-f]+)\"")));
    EXPECT_NE(svg.find("stroke=\"" + std::string(m[1]) + "\" stroke-width=\"2\"/><text"),
              std::string::npos)
        << "no legend line in " << m[1];
  }
  // The ids the end-to-end test looks for stay.
  for (const char* id : {"id=\"track1\"", "id=\"track2\"", "id=\"evader\"", "id=\"map\""})
    EXPECT_NE(svg.find(id), std::string::npos) << id;
}

TEST(FlightSvg, NoCaptureNoStarAndTheCaptureLabelStaysOnThePage) {
  FlightResult r = captured();
  r.phase = FlightPhase::kCapped;
  r.captured_by = -1;
  const std::string path = ::testing::TempDir() + "peg_capped.svg";
  write_flight_svg(path, trace(), r);
  std::string svg = read(path);
  EXPECT_EQ(svg.find("id=\"capture\""), std::string::npos);
  EXPECT_NE(svg.find(">fms peg fly: capped at step 3, 42.5 s flown</text>"), std::string::npos);

  // A capture in the north-east corner cell: its label is pulled left and down onto the page.
  FlightTrace t = trace();
  t.evader.back() = {5, 1};
  r = captured();
  r.evader = {5, 1};
  write_flight_svg(path, t, r);
  svg = read(path);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      svg, m, std::regex("<text id=\"capture-label\" x=\"([-0-9.]+)\" y=\"([-0-9.]+)\"")));
  const double width = 0.62 * 11 * std::string("captured at step 3").size();
  EXPECT_LE(std::stod(m[1]) + width, 34 + 600);
  EXPECT_GE(std::stod(m[2]), 60 + 12);
}

}  // namespace
}  // namespace fms::peg
