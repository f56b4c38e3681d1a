// libFuzzer target: the bytecode loader on arbitrary bytes. It must never crash, and whatever
// it accepts must verify and re-encode to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "bytecode/bytecode.h"
#include "bytecode/disasm.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto r = fms::bytecode::load(std::span<const std::uint8_t>(data, size), "fuzz.vclb");
  if (r) {
    if (!fms::bytecode::verify(*r)) std::abort();
    const auto again = fms::bytecode::encode(*r);
    if (again.size() != size || !std::equal(again.begin(), again.end(), data)) std::abort();
    (void)fms::bytecode::disassemble(*r);
  }
  return 0;
}
