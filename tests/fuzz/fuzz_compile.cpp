// libFuzzer target: the VCL compiler on arbitrary text. It must never crash or throw; a
// rejection must be explained by an error at a real line; whatever it accepts must be bytecode
// that the loader accepts byte for byte and the gate before flight passes (one envelope: what
// the compiler accepts, the gate accepts); and a formatted diagnostic must never fail.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view source(reinterpret_cast<const char*>(data), size);
  fms::compiler::CompileOptions options;
  options.file_name = "fuzz.vcl";
  options.threads = 1;
  const auto r = fms::compiler::compile(source, options);
  const std::size_t lines =
      1 + static_cast<std::size_t>(std::count(source.begin(), source.end(), '\n'));
  for (const auto& d : r.diagnostics) {
    if (d.message.empty() || d.line < 1 || d.line > lines || d.col < 1) std::abort();
    (void)fms::compiler::format_diagnostic(d, source);
  }
  if (r.ok != (r.error_count() == 0)) std::abort();
  if (r.ok) {
    const auto bytes = fms::bytecode::encode(r.program);
    const auto back = fms::bytecode::load(bytes, "fuzz.vclb");
    if (!back || fms::bytecode::encode(*back) != bytes) std::abort();
    const auto gate =
        fms::compiler::check_program(*back, options.profile, options.start, "fuzz.vclb");
    if (fms::compiler::error_count(gate) != 0) std::abort();
  }
  return 0;
}
