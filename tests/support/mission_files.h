// One table of mission files for every door of the one loader (compiler/loader/loader.h): the
// function itself, `vclc --check`, `vclc --disasm`, `fms fly`, and the console's `load`,
// in-process and over the link. Each door must load what the table says it loads and refuse
// what it refuses, with the same message. The bytecode files are written by hand from
// docs/bytecode.md (tests/compiler/vclb_writer.h), not by the compiler's encoder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "compiler/vclb_writer.h"

namespace fms::testing {

struct MissionFile {
  std::string name;          // the file's name: with the contents, it decides what the file is
  std::string contents;      // its bytes
  bool ok;                   // loaded (every door), or refused (every door)
  std::size_t instructions;  // when ok: the program's length
  std::string message;       // when refused: what every door says (after the file's name)
  // Refused by the gate alone (a verified program outside the envelope): `vclc --disasm`, which
  // shows what a file holds, reads it.
  bool gate_only = false;
};

inline std::string as_string(const std::vector<std::uint8_t>& bytes) {
  return {bytes.begin(), bytes.end()};
}

// Take off to 3 m above the origin and land, as bytecode.
inline std::string hop_bytecode() {
  vclb_writer::Writer w("hop.vcl");
  w.takeoff_to(0, 0, -3, 1).land(2);
  return as_string(w.bytes());
}

// The same hop in a QGroundControl .plan (docs/mission-exchange.md): take-off to 3 m at home,
// land there.
inline const char* kHopPlan = R"({
  "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
  "geoFence": {"circles": [], "polygons": [], "version": 2},
  "rallyPoints": {"points": [], "version": 2},
  "mission": {
    "cruiseSpeed": 5, "firmwareType": 12, "hoverSpeed": 5, "vehicleType": 2, "version": 2,
    "plannedHomePosition": [47.397742, 8.545594, 488],
    "items": [
      {"autoContinue": true, "command": 22, "doJumpId": 1, "frame": 3,
       "params": [0, 0, 0, null, 47.397742, 8.545594, 3], "type": "SimpleItem"},
      {"autoContinue": true, "command": 21, "doJumpId": 2, "frame": 3,
       "params": [0, 0, 0, null, 47.397742, 8.545594, 0], "type": "SimpleItem"}
    ]
  }
}
)";

// The same hop as a QGC WPL 110 file: home, take-off to 3 m, land.
inline const char* kHopWpl =
    "QGC WPL 110\n"
    "0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n"
    "1\t0\t3\t22\t0\t0\t0\t0\t47.397742\t8.545594\t3\t1\n"
    "2\t0\t3\t21\t0\t0\t0\t0\t47.397742\t8.545594\t0\t1\n";

inline std::vector<MissionFile> mission_files() {
  std::string damaged = hop_bytecode();
  damaged[1] = 'W';  // the magic is 1B 'V' 'C' 'L'
  vclb_writer::Writer deep("deep.vcl");
  deep.takeoff_to(0, 0, -3, 1).fly_to(10, 0, 30, 2, 2).land(3);  // 30 m below the ground
  return {
      {"hop.vcl", "# a hop\nTakeoffTo (0, 0, -3) abs\nLand\n", true, 2, ""},
      {"comments.vcl", "# nothing but comments\n// and another\n", false, 0,
       ": no flight command: nothing to fly"},
      {"empty.vcl", "", false, 0, ": no flight command: nothing to fly"},
      {"typo.vcl", "TakeoffTo (0, 0, -3) abs\nFlyTo (1, 2\nLand\n", false, 0,
       "expected ',' after '2'"},
      {"hop.vclb", hop_bytecode(), true, 2, ""},
      // Bytecode by its content, whatever the name says.
      {"hop.bin.vcl", hop_bytecode(), true, 2, ""},
      {"empty.vclb", "", false, 0, ": bad bytecode (truncated header)"},
      {"damaged.vclb", damaged, false, 0, ": bad bytecode (not a VCL bytecode file: bad magic)"},
      // A .vclb is bytecode by its name: VCL source in one is bad bytecode, never compiled.
      {"source.vclb", "TakeoffTo (0, 0, -3) abs\nLand\n", false, 0,
       ": bad bytecode (not a VCL bytecode file: bad magic)"},
      {"deep.vclb", as_string(deep.bytes()), false, 0,
       ": instruction 1 (line 2, FlyTo): altitude -30 m (z = 30) is below the floor", true},
      {"hop.plan", kHopPlan, true, 2, ""},
      // A .plan by its content, whatever the name says.
      {"hop-plan.txt", kHopPlan, true, 2, ""},
      {"hop.waypoints", kHopWpl, true, 2, ""},
      {"broken.plan", "{\"fileType\": \"Plan\"", false, 0, ": error: "},
  };
}

// Writes every file of the table into `dir` (created); returns their paths in table order.
inline std::vector<std::string> write_mission_files(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> paths;
  for (const MissionFile& f : mission_files()) {
    const std::filesystem::path p = dir / f.name;
    std::ofstream(p, std::ios::binary | std::ios::trunc) << f.contents;
    paths.push_back(p.string());
  }
  return paths;
}

}  // namespace fms::testing
