// The VCL sources that seed the mutation test and the fuzz replays: every mission in missions/
// and every case file in tests/compiler/cases/, sorted so that runs are reproducible.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

inline std::vector<std::string> seed_missions() {
  std::vector<std::string> out;
  for (const char* dir : {"missions", "tests/compiler/cases"}) {
    for (const auto& e :
         std::filesystem::directory_iterator(std::filesystem::path(FMS_SOURCE_DIR) / dir)) {
      if (e.path().extension() != ".vcl") continue;
      std::ifstream in(e.path(), std::ios::binary);
      std::ostringstream s;
      s << in.rdbuf();
      out.push_back(s.str());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}
