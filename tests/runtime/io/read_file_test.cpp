// fms::io::read_file: the whole file, or why not in the operating system's words.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "io/read_file.h"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fms_io_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

TEST(ReadFile, ReadsTheWholeFileBytesAsTheyAre) {
  const fs::path p = scratch("bytes.bin");
  std::string bytes(200'000, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7 % 256);
  std::ofstream(p, std::ios::binary) << bytes;
  const fms::Result<std::string> r = fms::io::read_file(p.string());
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_EQ(*r, bytes);
  std::ofstream(scratch("empty.vcl"), std::ios::binary);
  const fms::Result<std::string> e = fms::io::read_file(scratch("empty.vcl").string());
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->empty());
}

TEST(ReadFile, SaysWhyAFileCannotBeRead) {
  const std::string missing = scratch("nope.vcl").string();
  const fms::Result<std::string> m = fms::io::read_file(missing);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().text(), "cannot read " + missing + ": No such file or directory");
  EXPECT_TRUE(m.error().io());
  const std::string dir = scratch("").parent_path().string();
  const fms::Result<std::string> d = fms::io::read_file(dir);
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().text(), "cannot read " + dir + ": Is a directory");
  EXPECT_FALSE(fms::io::read_file(""));
}

TEST(ReadFile, SaysPermissionDenied) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  const fs::path p = scratch("secret.vcl");
  std::ofstream(p) << "Land\n";
  ::chmod(p.c_str(), 0);
  EXPECT_EQ(fms::io::read_file(p.string()).error().text(),
            "cannot read " + p.string() + ": Permission denied");
}

TEST(ReadFile, RefusesMoreThanItsLimit) {
  const fs::path p = scratch("big.vcl");
  std::ofstream(p) << std::string(100, 'x');
  EXPECT_TRUE(fms::io::read_file(p.string(), 100));
  EXPECT_EQ(fms::io::read_file(p.string(), 99).error().text(),
            "cannot read " + p.string() + ": larger than 99 bytes");
  // A device without an end is read only up to the limit.
  EXPECT_EQ(fms::io::read_file("/dev/zero", 1000).error().text(),
            "cannot read /dev/zero: larger than 1000 bytes");
}

}  // namespace
