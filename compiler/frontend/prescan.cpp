#include "compiler/frontend/prescan.h"

#include <algorithm>
#include <cstdio>

namespace fms::compiler::frontend {
namespace {

constexpr std::size_t kMaxLineBytes = 4096;
constexpr int kMaxParenDepth = 64;
constexpr int kMaxBraceDepth = 32;
constexpr std::size_t kChunkTargetBytes = 4 * 1024;

std::uint32_t column_of(std::string_view text, std::size_t line_begin, std::size_t at) {
  std::uint32_t col = 1;
  for (std::size_t i = line_begin; i < at && i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) ++col;
  }
  return col;
}

// Length of the valid UTF-8 sequence at s[i], or 0 if the bytes there are not valid UTF-8.
std::size_t utf8_sequence_length(std::string_view s, std::size_t i) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if ((b0 & 0xE0) == 0xC0) {
    n = 2;
    cp = b0 & 0x1F;
  } else if ((b0 & 0xF0) == 0xE0) {
    n = 3;
    cp = b0 & 0x0F;
  } else if ((b0 & 0xF8) == 0xF0) {
    n = 4;
    cp = b0 & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  static constexpr std::uint32_t kMinForLength[5] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMinForLength[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

// Where the next thing after blanks, line breaks and comments starts (text.size() if none).
std::size_t next_significant(std::string_view text, std::size_t i) {
  while (i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\f' || c == '\r' || c == '\n') {
      ++i;
    } else if (c == '#' || (c == '/' && i + 1 < text.size() && text[i + 1] == '/')) {
      i = std::min(text.find('\n', i), text.size());
    } else {
      return i;
    }
  }
  return text.size();
}

}  // namespace

void pre_scan(std::string_view source, const std::string& file, PreScan& out) {
  auto error = [&](std::uint32_t line, std::uint32_t col, std::string message) {
    out.diagnostics.push_back({file, line, col, Severity::kError, std::move(message)});
  };

  // A UTF-8 byte order mark, as some editors write, is not part of the mission.
  if (source.substr(0, 3) == "\xEF\xBB\xBF") {
    out.sanitised.assign(source);
    out.sanitised.replace(0, 3, " ");
    source = out.sanitised;
  }

  // Pass 1: UTF-8. Invalid bytes become '?' so the parser reports them as stray characters.
  bool ascii = true;
  for (char c : source) {
    if (static_cast<unsigned char>(c) >= 0x80) {
      ascii = false;
      break;
    }
  }
  std::string_view text = source;
  if (!ascii) {
    std::uint32_t line = 1;
    std::size_t line_begin = 0;
    std::size_t reported = 0;
    for (std::size_t i = 0; i < source.size();) {
      if (source[i] == '\n') {
        ++line;
        line_begin = i + 1;
      }
      const std::size_t n = utf8_sequence_length(source, i);
      if (n == 0) {
        if (out.sanitised.empty()) out.sanitised.assign(source);
        if (reported++ < 10) {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(source[i]));
          error(line, column_of(source, line_begin, i),
                std::string("invalid UTF-8 byte ") + hex + "; VCL files are UTF-8 text");
        }
        out.sanitised[i] = '?';
        ++i;
      } else {
        i += n;
      }
    }
    if (!out.sanitised.empty()) text = out.sanitised;
  }

  // Pass 2: structure. A top-level statement region runs from one brace-depth-0 line break
  // to the next; a guard violation blanks its whole region.
  int brace_depth = 0;
  std::uint32_t line = 1;
  std::size_t line_begin = 0;
  std::size_t region_begin = 0;
  bool region_bad = false;
  ChunkSpan current{0, 0, 1};
  std::size_t no_cut_before = 0;
  std::vector<std::pair<std::size_t, std::size_t>> blank;  // [begin, end) byte ranges

  auto close_region = [&](std::size_t end) {
    if (region_bad) blank.emplace_back(region_begin, end);
    region_bad = false;
    region_begin = end;
  };

  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    // One line at a time.
    const std::size_t eol_pos = text.find('\n', i);
    const std::size_t eol = eol_pos == std::string_view::npos ? n : eol_pos;
    if (eol - i > kMaxLineBytes && !region_bad) {
      error(line, 1,
            "line is longer than " + std::to_string(kMaxLineBytes) +
                " bytes; split it into statements");
      region_bad = true;
    }
    int paren_depth = 0;
    for (std::size_t k = i; k < eol; ++k) {
      const char c = text[k];
      if (c == '#' || (c == '/' && k + 1 < eol && text[k + 1] == '/')) break;  // comment
      if (c == '(') {
        if (++paren_depth > kMaxParenDepth && !region_bad) {
          error(line, column_of(text, line_begin, k),
                "parentheses nested deeper than " + std::to_string(kMaxParenDepth));
          region_bad = true;
        }
      } else if (c == ')') {
        paren_depth = std::max(0, paren_depth - 1);
      } else if (c == '{') {
        if (++brace_depth > kMaxBraceDepth && !region_bad) {
          error(line, column_of(text, line_begin, k),
                "blocks nested deeper than " + std::to_string(kMaxBraceDepth));
          region_bad = true;
        }
      } else if (c == '}') {
        brace_depth = std::max(0, brace_depth - 1);
      }
    }
    i = eol == n ? n : eol + 1;
    ++line;
    line_begin = i;
    if (brace_depth == 0) {
      close_region(i);
      bool cut = i == n;
      if (!cut && i - current.begin >= kChunkTargetBytes && i >= no_cut_before) {
        // A repeat's block may open lines after its head (repeat N NEWLINE* block): never
        // cut between them. Remember the '{', so blank lines before it are not rescanned.
        const std::size_t next = next_significant(text, i);
        if (next < n && text[next] == '{') {
          no_cut_before = next;
        } else {
          cut = true;
        }
      }
      if (cut) {
        current.end = i;
        out.chunks.push_back(current);
        current = {i, i, line};
      }
    }
  }
  if (region_begin < n) close_region(n);
  if (current.begin < n) {
    current.end = n;
    out.chunks.push_back(current);
  }
  if (!blank.empty()) {
    if (out.sanitised.empty()) out.sanitised.assign(text);
    for (const auto& [b, e] : blank) {
      for (std::size_t k = b; k < e; ++k) {
        if (out.sanitised[k] != '\n') out.sanitised[k] = ' ';
      }
    }
    text = out.sanitised;
  }
  out.text = text;
}

}  // namespace fms::compiler::frontend
