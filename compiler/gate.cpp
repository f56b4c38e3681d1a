// The gate before flight: a verified program flown on paper by the envelope (envelope.cpp), the
// messages placed at the instruction and its source line. Loops are flown lap by lap as the
// compiler does (stopping at a fixed point, after an error, or past the budget).
#include <algorithm>
#include <cstdint>

#include "compiler/compiler.h"
#include "compiler/envelope.h"
#include "compiler/reference_check.h"

namespace fms::compiler {
namespace {

using bytecode::Instruction;
using bytecode::Opcode;

constexpr std::uint64_t kFlightBudget = 20'000'000;  // instructions flown on paper, as lower.cpp

// "instruction 3 (line 7, FlyTo): ", "instruction 3 (item 2, FlyTo): " for an imported program.
std::string instruction_at(const Instruction& ins, std::size_t index, bool items) {
  std::string s = "instruction " + std::to_string(index) + " (";
  if (ins.line != 0) s += (items ? "item " : "line ") + std::to_string(ins.line) + ", ";
  return s + bytecode::info(ins.op).name + "): ";
}

}  // namespace

std::size_t error_count(const std::vector<Diagnostic>& diagnostics) {
  return static_cast<std::size_t>(
      std::count_if(diagnostics.begin(), diagnostics.end(),
                    [](const Diagnostic& d) { return d.severity == Severity::kError; }));
}

std::vector<Diagnostic> check_program(const bytecode::Program& program,
                                      const profile::VehicleProfile& profile,
                                      const StartState& start, const std::string& file_name,
                                      bool fragment) {
  std::vector<Diagnostic> out;
  if (const auto v = bytecode::verify(program); !v) {
    out.push_back({file_name, 0, 0, Severity::kError, "bad bytecode (" + v.error().message + ")"});
    return out;
  }
  const std::vector<Instruction>& code = program.code;
  std::size_t errors = 0;
  // A program imported from a .plan or .waypoints file numbers its instructions by item.
  const bool items = numbers_items(program.source_name);
  auto report = [&](std::size_t pc, Severity severity, std::string message) {
    if (severity == Severity::kError) ++errors;
    Diagnostic d{file_name, code[pc].line, 0, severity,
                 instruction_at(code[pc], pc, items) + message};
    d.instruction = static_cast<int>(pc);
    if (items) {
      d.item = static_cast<int>(code[pc].line);
      d.line = 0;
    }
    d.fragment = fragment;
    out.push_back(std::move(d));
  };

  // Operands, once per instruction: they are the same on every lap.
  std::size_t flights = 0;
  std::size_t last_flight = 0;
  const Envelope rules(profile, start);
  for (std::size_t pc = 0; pc < code.size(); ++pc) {
    const Instruction& ins = code[pc];
    if (ins.op == Opcode::kRepeat || ins.op == Opcode::kNext) continue;
    for (std::string& m : rules.operand_violations(ins)) report(pc, Severity::kError, std::move(m));
    if (flights > 0 && Envelope::passby_before_land(code[last_flight], ins))
      report(last_flight, Severity::kWarning, Envelope::passby_before_land_message());
    ++flights;
    last_flight = pc;
  }

  // The flight on paper.
  struct Loop {
    std::uint32_t left;  // laps still to fly, this one included
    std::uint32_t lap;
    std::uint32_t line;
    FlightState lap_start;
    std::size_t errors_at_entry;
  };
  Envelope envelope(profile, start);
  std::vector<Loop> loops;
  std::vector<std::string> found;
  std::uint64_t flown = 0;
  bool over_budget = false;
  for (std::size_t pc = 0; pc < code.size();) {
    const Instruction& ins = code[pc];
    if (ins.op == Opcode::kRepeat) {
      loops.push_back({ins.count, 1, ins.line, envelope.state(), errors});
      ++pc;
      continue;
    }
    if (ins.op == Opcode::kNext) {
      Loop& loop = loops.back();
      // Identical start states fly identical laps; after an error the rest would repeat it.
      const bool again = --loop.left > 0 && !over_budget && errors == loop.errors_at_entry &&
                         !envelope.state().uncertain && !(envelope.state() == loop.lap_start);
      if (again) {
        ++loop.lap;
        loop.lap_start = envelope.state();
        pc = ins.target;
      } else {
        loops.pop_back();
        ++pc;
      }
      continue;
    }
    if (++flown > kFlightBudget && !over_budget) {
      over_budget = true;
      report(pc, Severity::kWarning,
             "the loops fly more than " + std::to_string(kFlightBudget) +
                 " commands; later laps are not checked against the envelope");
    }
    std::string note;
    for (auto it = loops.rbegin(); it != loops.rend(); ++it) {
      if (it->lap > 1) {
        note = " (on lap " + std::to_string(it->lap) + " of the repeat at line " +
               std::to_string(it->line) + ")";
        break;
      }
    }
    envelope.set_note(std::move(note));
    envelope.fly(ins, found);
    for (std::string& m : found) report(pc, Severity::kError, std::move(m));
    found.clear();
    ++pc;
  }

  envelope.finish();
  // The path, on the flight modes' own reference, once every point rule holds.
  if (errors == 0 && flights > 0) {
    const ReferenceCheck check = check_reference(program, profile, start);
    for (const ReferenceFinding& f : check.errors) report(f.pc, Severity::kError, f.message);
    if (check.errors.empty() && check.cut_short) {
      out.push_back({file_name, 0, 0, Severity::kWarning, reference_cut_short_message()});
    }
  }
  if (!fragment && errors == 0) {
    if (flights == 0) {
      out.push_back({file_name, 0, 0, Severity::kWarning, "the program has no flight commands"});
    } else if (envelope.state().airborne) {
      report(last_flight, Severity::kWarning,
             "the mission never lands: the vehicle holds its last position until the operator "
             "commands it");
    }
  }
  std::stable_sort(out.begin(), out.end(), [&](const Diagnostic& a, const Diagnostic& b) {
    return a.line != b.line ? a.line < b.line : false;
  });
  return out;
}

}  // namespace fms::compiler
