// The VCL abstract syntax tree: our own types, each node stamped with its source position.
// ANTLR types never leave the front end (frontend.cpp); checks and codegen see only this.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bytecode/bytecode.h"

namespace fms::compiler {

struct Span {
  std::uint32_t line = 0;  // 1-based
  std::uint32_t col = 0;   // 1-based, characters
};

// A constant expression. Literals carry no heap allocation.
struct Expr {
  enum class Kind : std::uint8_t { kNumber, kName, kNeg, kAdd, kSub, kMul, kDiv };
  Kind kind = Kind::kNumber;
  double number = 0;           // kNumber
  std::string name;            // kName
  std::vector<Expr> operands;  // one for kNeg, two for the binary kinds
  Span span;
};

enum class Unit : std::uint8_t {
  kMps,
  kKmph,
  kFps,
  kKnots,
  kMph,  // velocity (kmps is read as km/h, see docs/vcl.md)
  kDeg,
  kRad,  // angle
  kSec,
  kMin,  // duration
  kM,
  kFt,  // length
};

// "12 mps", "90 deg": a value with its unit, converted to SI by the checker.
struct Quantity {
  Expr value;
  Unit unit = Unit::kM;
  Span span;  // the value's first token
  Span unit_span;
};

// "(x, y, z)" or a waypoint name.
struct Coord {
  std::optional<std::string> waypoint;
  Expr x, y, z;
  Span span;
};

struct Command {
  bytecode::Opcode op = bytecode::Opcode::kLand;
  Coord coord;  // TakeoffTo, Hover, FlyTo, MoveTo
  bytecode::Frame frame = bytecode::Frame::kAbs;
  std::optional<Quantity> vel;               // FlyTo, MoveTo, BankToTurn
  std::optional<Quantity> heading;           // heading=..., Hover, FlyTo, MoveTo
  std::optional<Quantity> duration;          // Hover
  std::optional<Quantity> turn;              // BankToTurn
  std::optional<Quantity> radius;            // BankToTurn
  std::optional<bytecode::Transit> transit;  // FlyTo
  bool autoheading = false;                  // FlyTo, MoveTo
  Span autoheading_span;
  Span transit_span;
};

struct Statement {
  // kInvalid stands for a statement dropped after a syntax error.
  enum class Kind : std::uint8_t { kCommand, kConst, kWaypoint, kRepeat, kInvalid };
  Kind kind = Kind::kCommand;
  Span span;         // the statement's first token
  Command command;   // kCommand
  std::string name;  // kConst, kWaypoint
  Span name_span;
  Expr value;                   // kConst; kRepeat: the count
  Coord coord;                  // kWaypoint
  std::vector<Statement> body;  // kRepeat
  // kRepeat whose block reached the end of the file without its '}' (reported as a syntax
  // error): its body is still checked, once, so that the missing brace hides no later error;
  // its laps are not flown (where the block was meant to end is unknown).
  bool unclosed = false;
};

}  // namespace fms::compiler
