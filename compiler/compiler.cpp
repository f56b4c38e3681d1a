// compile(): the front end and lowering (lower.cpp, which runs the envelope on every
// instruction), then the bytecode verifier; and the diagnostics' text form.
#include "compiler/compiler.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "compiler/lower.h"

namespace fms::compiler {

const char* severity_name(Severity s) {
  switch (s) {
    case Severity::kError:
      return "error";
    case Severity::kWarning:
      return "warning";
    case Severity::kNote:
      return "note";
  }
  return "error";
}

std::string where(const Diagnostic& d) {
  const std::string line = d.line > 0 ? "line " + std::to_string(d.line) : "";
  std::string item;
  if (d.item >= 0) {
    item = "item " + std::to_string(d.item);
    if (d.command >= 0) item += " (command " + std::to_string(d.command) + ")";
  }
  if (d.instruction >= 0) {
    std::string s = "instruction " + std::to_string(d.instruction);
    if (!item.empty()) return s + " (" + item + ")";
    return line.empty() ? s : s + " (" + line + ")";
  }
  if (!item.empty()) return line.empty() ? item : line + ", " + item;
  if (d.fragment) return line.empty() ? d.file : d.file + ", " + line;
  return line;
}

bool numbers_items(std::string_view source_name) {
  std::string lower(source_name);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return lower.ends_with(".plan") || lower.ends_with(".waypoints") || lower.ends_with(".wpl");
}

std::string fragment_name(std::size_t number, double t_s) {
  std::ostringstream os;
  os.precision(6);
  os << "fragment " << number << " at t=" << (std::fabs(t_s) < 5e-7 ? 0.0 : t_s) << " s";
  return os.str();
}

std::string line_label(std::string_view source, std::uint32_t line, std::string_view mission) {
  const std::string own = (numbers_items(source) ? "item " : "line ") + std::to_string(line);
  if (source.empty() || mission.empty() || source == mission) return own;
  return std::string(source) + ", " + own;
}

std::size_t CompileResult::error_count() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kError; }));
}

std::size_t CompileResult::warning_count() const {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kWarning; }));
}

StartState default_start(const bytecode::Program& program) {
  StartState s;
  s.position_given = true;
  for (const bytecode::Instruction& ins : program.code) {
    if (!bytecode::is_flight(ins.op)) continue;
    if (ins.op == bytecode::Opcode::kTakeoffTo && ins.frame == bytecode::Frame::kAbs) {
      s.x = ins.x;
      s.y = ins.y;
    }
    break;
  }
  return s;
}

CompileResult compile(std::string_view source, const CompileOptions& options) {
  CompileResult result;
  result.program.source_name = options.file_name;
  lower(source, options, result);
  std::stable_sort(result.diagnostics.begin(), result.diagnostics.end(),
                   [](const Diagnostic& a, const Diagnostic& b) {
                     return a.line != b.line ? a.line < b.line : a.col < b.col;
                   });
  result.ok = result.error_count() == 0;
  if (result.ok) {
    // The verifier is the contract with the VM: the compiler must never emit what it rejects.
    if (const auto v = bytecode::verify(result.program); !v) {
      result.ok = false;
      result.diagnostics.push_back(
          {options.file_name, 1, 1, Severity::kError,
           "internal compiler error: emitted bytecode fails verification: " + v.error().message});
    }
  }
  if (!result.ok) result.program.code.clear();
  if (options.fragment)
    for (Diagnostic& d : result.diagnostics) d.fragment = true;
  return result;
}

std::string format_diagnostic(const Diagnostic& d, std::string_view source) {
  if (d.col == 0) {  // the gate's: the message names the instruction
    return d.file + ": " + (d.severity == Severity::kError ? "" : severity_name(d.severity)) +
           (d.severity == Severity::kError ? "" : ": ") + d.message + "\n";
  }
  std::string out = d.file + ":" + std::to_string(d.line) + ":" + std::to_string(d.col) + ": " +
                    severity_name(d.severity) + ": " + d.message + "\n";
  // The source line and a caret under the column (columns count characters, not bytes).
  std::size_t begin = 0;
  for (std::uint32_t l = 1; l < d.line; ++l) {
    const std::size_t nl = source.find('\n', begin);
    if (nl == std::string_view::npos) return out;
    begin = nl + 1;
  }
  if (begin > source.size()) return out;
  std::size_t end = source.find('\n', begin);
  if (end == std::string_view::npos) end = source.size();
  std::string_view text = source.substr(begin, end - begin);
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  if (text.size() > 200) return out;  // a caret under a 4 KB line helps nobody
  out += "    ";
  out += text;
  out += "\n    ";
  std::uint32_t col = 1;
  for (std::size_t i = 0; i < text.size() && col < d.col; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c & 0xC0) == 0x80) continue;
    out += c == '\t' ? '\t' : ' ';
    ++col;
  }
  out += "^\n";
  return out;
}

}  // namespace fms::compiler
