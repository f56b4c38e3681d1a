// Running a built tool from a test: its exit status, standard output and standard error, and
// temporary files unique per test and process (ctest runs several build trees side by side).
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace fms::testing {

struct ToolRun {
  int status = -1;  // the exit status; -1 if it could not run or died of a signal
  std::string out, err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// PREFIX_<pid>_<suite>_<test>_NAME in the temporary directory.
inline std::string temp_path(const std::string& prefix, const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : test) {
    if (c == '/') c = '_';
  }
  return (std::filesystem::temp_directory_path() /
          (prefix + "_" + std::to_string(getpid()) + "_" + test + "_" + name))
      .string();
}

// Runs `command` (a shell command line) and collects what it printed.
inline ToolRun run_tool(const std::string& command, const std::string& prefix) {
  const std::string err = temp_path(prefix, "stderr.txt");
  ToolRun r;
  FILE* p = popen((command + " 2>" + err).c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int raw = pclose(p);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.err = slurp(err);
  std::filesystem::remove(err);
  return r;
}

}  // namespace fms::testing
