// fms::io::write_file: the whole file through a temporary one, standard output for "-", and
// why not in the operating system's words.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "io/read_file.h"
#include "io/write_file.h"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("fms_io_write_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

TEST(WriteFile, WritesTheWholeFileAndReplacesAnOldOne) {
  const fs::path p = scratch("out.svg");
  ASSERT_TRUE(fms::io::write_file(p.string(), std::string(100'000, 'a')));
  std::string bytes(70'000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 13 % 256);
  const fms::Result<> w = fms::io::write_file(p.string(), bytes);
  ASSERT_TRUE(w) << w.error().text();
  EXPECT_EQ(fms::io::read_file(p.string()).value(), bytes);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}

TEST(WriteFile, SaysWhyAFileCannotBeWrittenAndLeavesNothingBehind) {
  const std::string in_missing_dir = scratch("no-such-dir").string() + "/x.svg";
  const fms::Result<> m = fms::io::write_file(in_missing_dir, "<svg/>");
  ASSERT_FALSE(m);
  EXPECT_TRUE(m.error().io());
  EXPECT_EQ(m.error().text(), "cannot write " + in_missing_dir + ": No such file or directory");
  const fs::path dir = scratch("a-directory");
  fs::create_directories(dir);
  const fms::Result<> d = fms::io::write_file(dir.string(), "x");
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().text(), "cannot write " + dir.string() + ": Is a directory");
  EXPECT_FALSE(fs::exists(dir.string() + ".tmp"));
  EXPECT_EQ(fms::io::write_file("", "x").error().text(), "cannot write '': no file name given");
}

TEST(WriteFile, DashIsStandardOutputAndNoFileNamedDash) {
  const fs::path cwd = fs::current_path();
  fs::current_path(scratch(""));
  testing::internal::CaptureStdout();
  const fms::Result<> r = fms::io::write_file("-", "<svg/>\n");
  const std::string out = testing::internal::GetCapturedStdout();
  const bool dash_file = fs::exists("-");
  fs::current_path(cwd);
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_EQ(out, "<svg/>\n");
  EXPECT_FALSE(dash_file);
  EXPECT_TRUE(fms::io::is_standard_output("-"));
  EXPECT_FALSE(fms::io::is_standard_output("./-"));
}

}  // namespace
