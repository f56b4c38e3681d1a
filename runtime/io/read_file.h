// Reading a whole file into memory, the one way the tree does it: missions, bytecode, vehicle
// profiles, Lua scripts and console scripts. A failure says why in the operating system's words
// ("cannot read nope.vcl: No such file or directory", "... Permission denied", "... Is a
// directory"), never as a stream exception.
#pragma once

#include <cstddef>
#include <string>

#include "result/result.h"

namespace fms::io {

// Larger files are refused rather than read (a device such as /dev/zero never ends).
inline constexpr std::size_t kMaxFileBytes = std::size_t{1} << 30;  // 1 GiB

// The file at `path`, whole: its bytes, or an I/O error (ErrorKind::kIo) whose text is
// "cannot read PATH: REASON". Regular files, pipes and devices are read to their end (at most
// max_bytes); a directory is refused as one.
Result<std::string> read_file(const std::string& path, std::size_t max_bytes = kMaxFileBytes);

}  // namespace fms::io
