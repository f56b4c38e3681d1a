// libFuzzer target: .plan / QGC WPL import on arbitrary bytes, read both ways (the file name
// says .plan, then .waypoints; the content decides first). It must never crash or throw; a
// rejection must carry an error with a message; whatever it accepts must be bytecode the loader
// accepts, and must export to both formats and import again.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "bytecode/bytecode.h"
#include "compiler/exchange/exchange.h"

namespace {

void check(std::string_view text, const char* name) {
  fms::exchange::ImportOptions io;
  io.compile.file_name = name;
  io.compile.threads = 1;
  const auto r = fms::exchange::import_mission(text, io);
  for (const auto& d : r.diagnostics) {
    if (d.message.empty() || d.file != name) std::abort();
    if (fms::exchange::format_diagnostic(d).empty()) std::abort();
  }
  if (r.ok != (r.error_count() == 0)) std::abort();
  if (!r.ok) {
    if (!r.program.code.empty()) std::abort();
    return;
  }
  const auto bytes = fms::bytecode::encode(r.program);
  const auto back = fms::bytecode::load(bytes, "fuzz.vclb");
  if (!back || fms::bytecode::encode(*back) != bytes) std::abort();
  if (r.program.code.empty()) return;  // nothing to export (QGroundControl wants an item)
  for (const auto format : {fms::exchange::Format::kPlan, fms::exchange::Format::kWpl}) {
    fms::exchange::ExportOptions eo;
    eo.profile.home = r.origin;
    const auto out = fms::exchange::export_mission(r.program, format, eo);
    if (!out) std::abort();
    fms::exchange::ImportOptions again;
    again.compile.file_name =
        format == fms::exchange::Format::kPlan ? "again.plan" : "again.waypoints";
    again.compile.threads = 1;
    if (!fms::exchange::import_mission(out->text, again).ok) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  check(text, "fuzz.plan");
  check(text, "fuzz.waypoints");
  return 0;
}
