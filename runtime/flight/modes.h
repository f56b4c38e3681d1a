// One constructor per flight mode; make_mode (mode.h) picks by opcode. Each lives in its own file.
#pragma once

#include <memory>

#include "bytecode/bytecode.h"
#include "flight/mode.h"

namespace fms::flight {

std::unique_ptr<Mode> make_takeoff_to(const bytecode::Instruction& ins,
                                      const profile::VehicleProfile& p);
std::unique_ptr<Mode> make_hover(const bytecode::Instruction& ins,
                                 const profile::VehicleProfile& p);
std::unique_ptr<Mode> make_fly_to(const bytecode::Instruction& ins,
                                  const profile::VehicleProfile& p);
std::unique_ptr<Mode> make_move_to(const bytecode::Instruction& ins,
                                   const profile::VehicleProfile& p);
std::unique_ptr<Mode> make_bank_to_turn(const bytecode::Instruction& ins,
                                        const profile::VehicleProfile& p);
std::unique_ptr<Mode> make_land(const bytecode::Instruction& ins, const profile::VehicleProfile& p);

}  // namespace fms::flight
