// The pre-scan before the parser: UTF-8, recursion guards, and chunking at top-level line
// breaks, so chunks can be parsed in parallel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "compiler/compiler.h"

namespace fms::compiler::frontend {

struct ChunkSpan {
  std::size_t begin = 0, end = 0;  // byte offsets into the (sanitised) text
  std::uint32_t first_line = 1;
};

// Validates UTF-8, guards the parser's recursion (line length, nesting), and cuts the text
// into chunks at top-level line breaks. Offending regions are blanked (line breaks kept, so
// positions stay true) after their error is reported. Returns the text the parser sees.
struct PreScan {
  std::string_view text;
  std::string sanitised;  // used only when something had to be changed
  std::vector<ChunkSpan> chunks;
  std::vector<Diagnostic> diagnostics;
};

void pre_scan(std::string_view source, const std::string& file, PreScan& out);

}  // namespace fms::compiler::frontend
