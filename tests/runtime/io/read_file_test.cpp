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
  const fms::io::FileText r = fms::io::read_file(p.string());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.bytes, bytes);
  EXPECT_TRUE(r.error.empty());
  std::ofstream(scratch("empty.vcl"), std::ios::binary);
  const fms::io::FileText e = fms::io::read_file(scratch("empty.vcl").string());
  EXPECT_TRUE(e.ok);
  EXPECT_TRUE(e.bytes.empty());
}

TEST(ReadFile, SaysWhyAFileCannotBeRead) {
  const std::string missing = scratch("nope.vcl").string();
  EXPECT_EQ(fms::io::read_file(missing).error,
            "cannot read " + missing + ": No such file or directory");
  const std::string dir = scratch("").parent_path().string();
  const fms::io::FileText d = fms::io::read_file(dir);
  EXPECT_FALSE(d.ok);
  EXPECT_EQ(d.error, "cannot read " + dir + ": Is a directory");
  EXPECT_FALSE(fms::io::read_file("").ok);
}

TEST(ReadFile, SaysPermissionDenied) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  const fs::path p = scratch("secret.vcl");
  std::ofstream(p) << "Land\n";
  ::chmod(p.c_str(), 0);
  EXPECT_EQ(fms::io::read_file(p.string()).error,
            "cannot read " + p.string() + ": Permission denied");
}

TEST(ReadFile, RefusesMoreThanItsLimit) {
  const fs::path p = scratch("big.vcl");
  std::ofstream(p) << std::string(100, 'x');
  EXPECT_TRUE(fms::io::read_file(p.string(), 100).ok);
  EXPECT_EQ(fms::io::read_file(p.string(), 99).error,
            "cannot read " + p.string() + ": larger than 99 bytes");
  // A device without an end is read only up to the limit.
  EXPECT_EQ(fms::io::read_file("/dev/zero", 1000).error,
            "cannot read /dev/zero: larger than 1000 bytes");
}

}  // namespace
