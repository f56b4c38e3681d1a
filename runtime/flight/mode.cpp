#include "flight/mode.h"

#include "flight/modes.h"

namespace fms::flight {

std::unique_ptr<Mode> make_mode(const bytecode::Instruction& ins,
                                const profile::VehicleProfile& p) {
  using bytecode::Opcode;
  switch (ins.op) {
    case Opcode::kTakeoffTo:
      return make_takeoff_to(ins, p);
    case Opcode::kHover:
      return make_hover(ins, p);
    case Opcode::kFlyTo:
      return make_fly_to(ins, p);
    case Opcode::kMoveTo:
      return make_move_to(ins, p);
    case Opcode::kBankToTurn:
      return make_bank_to_turn(ins, p);
    case Opcode::kLand:
      return make_land(ins, p);
    case Opcode::kRepeat:
    case Opcode::kNext:
      break;
  }
  return nullptr;
}

}  // namespace fms::flight
