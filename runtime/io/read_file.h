// Reading a whole file into memory, the one way the tree does it: missions, bytecode, vehicle
// profiles, Lua scripts and console scripts. A failure says why in the operating system's words
// ("cannot read nope.vcl: No such file or directory", "... Permission denied", "... Is a
// directory"), never as a stream exception.
#pragma once

#include <cstddef>
#include <string>

namespace fms::io {

// Larger files are refused rather than read (a device such as /dev/zero never ends).
inline constexpr std::size_t kMaxFileBytes = std::size_t{1} << 30;  // 1 GiB

struct FileText {
  bool ok = false;
  std::string bytes;  // the file's contents, when ok
  std::string error;  // when !ok: "cannot read PATH: REASON"
};

// The file at `path`, whole. Regular files, pipes and devices are read to their end (at most
// max_bytes); a directory is refused as one.
FileText read_file(const std::string& path, std::size_t max_bytes = kMaxFileBytes);

}  // namespace fms::io
