// Writing a whole file, the one way the tree's output options do it (fms fly --svg, --geojson,
// --kml, fms plan --svg, fms peg search --out, fms peg fly --svg): the bytes go to a temporary
// file beside the target, renamed over it, so a reader never sees half a file and a failed
// write leaves the old one; "-" is standard output, as for vclc -o -.
#pragma once

#include <string>
#include <string_view>

#include "result/result.h"

namespace fms::io {

// The name an output option takes for standard output.
inline constexpr std::string_view kStandardOutput = "-";
inline bool is_standard_output(std::string_view path) {
  return path == kStandardOutput;
}

// `bytes` into the file at `path` (or on standard output for "-", flushed), or an I/O error
// (ErrorKind::kIo) whose text is "cannot write PATH: REASON".
Result<> write_file(const std::string& path, std::string_view bytes);

}  // namespace fms::io
