#include "compiler/frontend/converter.h"

#include <cassert>
#include <charconv>
#include <limits>

#include "compiler/frontend/keywords.h"
#include "compiler/frontend/syntax_errors.h"

namespace fms::compiler::frontend {
namespace {

using antlr4::Token;
using vcl::gen::VclParser;

// Positional access: a statement that parsed without an exception has exactly the shape its
// rule spells out (every error unwinds to the statement), so children are taken by index and
// static_cast. The generated accessors would dynamic_cast every child on every call, which
// cost a third of the compile time.
using antlr4::ParserRuleContext;
using antlr4::tree::ParseTree;
using antlr4::tree::TerminalNode;

// Debug builds check each of those assumptions as it is relied on: a grammar change that moves a
// child fails here, not as a wrong AST.
ParserRuleContext* rule_at(ParseTree* ctx, std::size_t i) {
  assert(i < ctx->children.size() && "the converter expected more children");
  assert(dynamic_cast<ParserRuleContext*>(ctx->children[i]) && "expected a rule, not a token");
  return static_cast<ParserRuleContext*>(ctx->children[i]);
}
Token* token_at(ParseTree* ctx, std::size_t i) {
  assert(i < ctx->children.size() && "the converter expected more children");
  assert(dynamic_cast<TerminalNode*>(ctx->children[i]) && "expected a token, not a rule");
  return static_cast<TerminalNode*>(ctx->children[i])->getSymbol();
}
// The rule the converter is about to read as `rule` (debug builds only).
void expect_rule([[maybe_unused]] ParserRuleContext* ctx, [[maybe_unused]] std::size_t rule) {
  assert(ctx->getRuleIndex() == rule && "the converter met a different rule than it reads");
}

class Converter {
 public:
  Converter(const std::string& file, std::vector<Diagnostic>& diagnostics, std::string_view text,
            bool ascii)
      : file_(file), diagnostics_(diagnostics), text_(text), ascii_(ascii) {}

  // chunk : (statement | sep)* EOF ;
  void chunk(VclParser::ChunkContext* ctx, std::vector<Statement>& out) {
    out.reserve(ctx->children.size() / 2 + 1);  // statements alternate with line breaks
    items(ctx, 0, ctx->children.size(), out);
  }

 private:
  static Span span_of(Token* t) {
    return {static_cast<std::uint32_t>(t->getLine()),
            static_cast<std::uint32_t>(t->getCharPositionInLine()) + 1};
  }
  static Span span_of(ParseTree* ctx) {
    return span_of(static_cast<ParserRuleContext*>(ctx)->getStart());
  }

  void error(Span at, std::string message) {
    diagnostics_.push_back({file_, at.line, at.col, Severity::kError, std::move(message)});
  }

  std::string_view text_of(Token* t) {
    if (!ascii_) {
      scratch_ = token_text(t);
      return scratch_;
    }
    // Token indices count code points; in ASCII text they are byte offsets.
    const std::size_t start = t->getStartIndex();
    return trim_blanks(text_.substr(start, t->getStopIndex() + 1 - start));
  }

  // The (statement | sep)* of a chunk or a block, children [begin, end). Two statements need a
  // separator between them.
  void items(ParseTree* ctx, std::size_t begin, std::size_t end, std::vector<Statement>& out) {
    bool need_separator = false;
    for (std::size_t i = begin; i < end; ++i) {
      auto* child = dynamic_cast<ParserRuleContext*>(ctx->children[i]);
      if (!child) {
        // A separator, a brace, or a token that error recovery skipped (never a separator:
        // recovery stops at them).
        const std::size_t type =
            static_cast<TerminalNode*>(ctx->children[i])->getSymbol()->getType();
        if (type == VclParser::NEWLINE || type == VclParser::SEMI) need_separator = false;
        continue;
      }
      const bool separated = !need_separator;
      if (!separated) {
        error(span_of(child),
              "expected a newline or ';' before " + token_display(child->getStart()));
      }
      need_separator = true;
      if (separated && child->exception && unclosed_repeat(child)) {
        // A block that ran to the end of the file without its '}' (already reported): its
        // statements parsed on their own, so they are checked as written, not hidden.
        out.emplace_back();
        Statement& s = out.back();
        s.span = span_of(child);
        s.kind = Statement::Kind::kRepeat;
        s.unclosed = true;
        ParserRuleContext* alt = rule_at(child, 0);
        s.value = expr(rule_at(alt, 1));
        ParseTree* block = alt->children.back();
        items(block, 1, block->children.size(), s.body);
        continue;
      }
      if (child->exception || !separated) {
        // Already reported; the placeholder tells the checker that the flight state is now
        // uncertain, so it does not pile consequential errors on the syntax error (a statement
        // run into the one before it is the syntax error's, and is not checked either).
        Statement invalid;
        invalid.kind = Statement::Kind::kInvalid;
        invalid.span = span_of(child);
        out.push_back(std::move(invalid));
        continue;
      }
      out.emplace_back();
      if (!statement(child, out.back())) out.pop_back();
    }
  }

  // statement : repeatBlock, whose only error is its block's missing '}' at the end of the file:
  // the count parsed, the block opened, and the block (which resynchronises at every statement
  // inside it) failed on the end of the file.
  static bool unclosed_repeat(ParserRuleContext* statement) {
    if (statement->children.size() != 1) return false;
    auto* alt = dynamic_cast<VclParser::RepeatBlockContext*>(statement->children[0]);
    if (!alt || alt->children.size() < 3) return false;
    auto* count = dynamic_cast<ParserRuleContext*>(alt->children[1]);
    auto* block = dynamic_cast<VclParser::BlockContext*>(alt->children.back());
    if (!count || count->exception || !block || !block->exception) return false;
    if (block->children.empty()) return false;
    auto* open = dynamic_cast<TerminalNode*>(block->children[0]);
    if (!open || open->getSymbol()->getType() != VclParser::LBRACE) return false;
    try {
      std::rethrow_exception(block->exception);
    } catch (const antlr4::RecognitionException& e) {
      return e.getOffendingToken() && e.getOffendingToken()->getType() == Token::EOF;
    } catch (...) {
    }
    return false;
  }

  // statement : constDecl | waypointDecl | repeatBlock | command ;
  bool statement(ParserRuleContext* ctx, Statement& s) {
    s.span = span_of(ctx);
    ParserRuleContext* alt = rule_at(ctx, 0);
    switch (alt->getRuleIndex()) {
      case VclParser::RuleConstDecl:
        // constDecl : K_CONST IDENT ASSIGN expr ;
        s.kind = Statement::Kind::kConst;
        s.name = std::string(text_of(token_at(alt, 1)));
        s.name_span = span_of(token_at(alt, 1));
        s.value = expr(rule_at(alt, 3));
        return true;
      case VclParser::RuleWaypointDecl:
        // waypointDecl : K_WAYPOINT IDENT ASSIGN coord ;
        s.kind = Statement::Kind::kWaypoint;
        s.name = std::string(text_of(token_at(alt, 1)));
        s.name_span = span_of(token_at(alt, 1));
        s.coord = coord(rule_at(alt, 3));
        return true;
      case VclParser::RuleRepeatBlock: {
        // repeatBlock : K_REPEAT expr NEWLINE* block ;   block : LBRACE (statement | sep)* RBRACE ;
        s.kind = Statement::Kind::kRepeat;
        s.value = expr(rule_at(alt, 1));
        ParseTree* block = alt->children.back();
        items(block, 0, block->children.size(), s.body);
        return true;
      }
      default:
        s.kind = Statement::Kind::kCommand;
        return command(alt, s.command);
    }
  }

  // The command rules; ctx is the statement's alternative.
  bool command(ParserRuleContext* ctx, Command& cmd) {
    using bytecode::Opcode;
    const std::size_t n = ctx->children.size();
    switch (ctx->getRuleIndex()) {
      case VclParser::RuleTakeoffTo:
        // takeoffTo : K_TAKEOFFTO coord (K_ABS | K_REL) ;
        cmd.op = Opcode::kTakeoffTo;
        cmd.coord = coord(rule_at(ctx, 1));
        cmd.frame = frame(token_at(ctx, 2));
        return true;
      case VclParser::RuleHover:
        // hover : K_HOVER coord (K_ABS | K_REL) headingSpec? expr (K_SEC | K_MIN) ;
        cmd.op = Opcode::kHover;
        cmd.coord = coord(rule_at(ctx, 1));
        cmd.frame = frame(token_at(ctx, 2));
        if (n == 6) cmd.heading = quantity(rule_at(ctx, 3), 2);
        cmd.duration = quantity(ctx, n - 2);
        return true;
      case VclParser::RuleFlyTo:
      case VclParser::RuleMoveTo:
        // flyTo : K_FLYTO coord (K_ABS | K_REL) flyOption* ;
        // moveTo : K_MOVETO coord (K_ABS | K_REL) moveOption* ;
        cmd.op = ctx->getRuleIndex() == VclParser::RuleFlyTo ? Opcode::kFlyTo : Opcode::kMoveTo;
        cmd.coord = coord(rule_at(ctx, 1));
        cmd.frame = frame(token_at(ctx, 2));
        for (std::size_t i = 3; i < n; ++i) option(rule_at(ctx, i), cmd);
        return true;
      case VclParser::RuleBankToTurn:
        // bankToTurn : K_BANKTOTURN expr (K_DEG | K_RAD) bankOption* ;
        cmd.op = Opcode::kBankToTurn;
        cmd.turn = quantity(ctx, 1);
        for (std::size_t i = 3; i < n; ++i) bank_option(rule_at(ctx, i), cmd);
        return true;
      case VclParser::RuleLand:
        // land : K_LAND ;
        cmd.op = Opcode::kLand;
        return true;
      default:
        return false;
    }
  }

  // flyOption : velocitySpec | K_PASSBY | K_STOPOVER | K_AUTOHEADING | headingSpec ;
  // moveOption : velocitySpec | K_AUTOHEADING | headingSpec ;
  void option(ParserRuleContext* ctx, Command& cmd) {
    Token* first = ctx->getStart();
    switch (first->getType()) {
      case VclParser::K_VEL:
        set_vel(cmd, quantity(rule_at(ctx, 0), 1));
        break;
      case VclParser::K_PASSBY:
        set_transit(cmd, bytecode::Transit::kPassby, first);
        break;
      case VclParser::K_STOPOVER:
        set_transit(cmd, bytecode::Transit::kStopover, first);
        break;
      case VclParser::K_AUTOHEADING:
        set_autoheading(cmd, first);
        break;
      case VclParser::K_HEADING:
        set_heading(cmd, rule_at(ctx, 0));
        break;
      default:
        break;
    }
  }

  // bankOption : K_RADIUS expr (K_M | K_FT) | velocitySpec | expr (K_M | K_FT | velocity unit) ;
  void bank_option(ParserRuleContext* ctx, Command& cmd) {
    switch (ctx->getStart()->getType()) {
      case VclParser::K_RADIUS:
        set_radius(cmd, quantity(ctx, 1));
        break;
      case VclParser::K_VEL:
        set_vel(cmd, quantity(rule_at(ctx, 0), 1));
        break;
      default: {
        Quantity q = quantity(ctx, 0);
        if (dimension_is_length(q.unit)) {
          set_radius(cmd, std::move(q));
        } else {
          set_vel(cmd, std::move(q));
        }
      }
    }
  }

  static bool dimension_is_length(Unit u) { return u == Unit::kM || u == Unit::kFt; }

  void set_vel(Command& cmd, Quantity q) {
    if (cmd.vel) {
      error(q.span, "the velocity is given twice");
      return;
    }
    cmd.vel = std::move(q);
  }
  void set_radius(Command& cmd, Quantity q) {
    if (cmd.radius) {
      error(q.span, "the radius is given twice");
      return;
    }
    cmd.radius = std::move(q);
  }
  void set_transit(Command& cmd, bytecode::Transit t, Token* tok) {
    if (cmd.transit) {
      error(span_of(tok), *cmd.transit == t ? "'" + token_text(tok) + "' is given twice"
                                            : "passby and stopover exclude each other");
      return;
    }
    cmd.transit = t;
    cmd.transit_span = span_of(tok);
  }
  void set_autoheading(Command& cmd, Token* tok) {
    if (cmd.autoheading || cmd.heading) {
      error(span_of(tok), cmd.autoheading ? "autoheading is given twice"
                                          : "autoheading and heading= exclude each other");
      return;
    }
    cmd.autoheading = true;
    cmd.autoheading_span = span_of(tok);
  }
  // headingSpec : K_HEADING ASSIGN expr (K_DEG | K_RAD) ;
  void set_heading(Command& cmd, ParserRuleContext* h) {
    expect_rule(h, VclParser::RuleHeadingSpec);
    if (cmd.autoheading || cmd.heading) {
      error(span_of(h), cmd.heading ? "heading= is given twice"
                                    : "autoheading and heading= exclude each other");
      return;
    }
    cmd.heading = quantity(h, 2);
  }

  // coord : LPAREN expr COMMA expr COMMA expr RPAREN | IDENT ;
  Coord coord(ParserRuleContext* ctx) {
    expect_rule(ctx, VclParser::RuleCoord);
    Coord c;
    c.span = span_of(ctx);
    if (ctx->children.size() == 1) {
      c.waypoint = std::string(text_of(token_at(ctx, 0)));
    } else {
      c.x = expr(rule_at(ctx, 1));
      c.y = expr(rule_at(ctx, 3));
      c.z = expr(rule_at(ctx, 5));
    }
    return c;
  }

  static bytecode::Frame frame(Token* t) {
    return t->getType() == VclParser::K_REL ? bytecode::Frame::kRel : bytecode::Frame::kAbs;
  }

  // The value at child i of ctx (an expr) and the unit token right after it.
  Quantity quantity(ParserRuleContext* ctx, std::size_t i) {
    Quantity q;
    q.value = expr(rule_at(ctx, i));
    q.span = q.value.span;
    Token* t = token_at(ctx, i + 1);
    q.unit_span = span_of(t);
    q.unit = unit(t->getType());
    return q;
  }

  static Unit unit(std::size_t token) {
    switch (token) {
      case VclParser::K_MPS:
        return Unit::kMps;
      case VclParser::K_KMPS:
      case VclParser::K_KMPH:
        return Unit::kKmph;
      case VclParser::K_FPS:
        return Unit::kFps;
      case VclParser::K_KNOTS:
        return Unit::kKnots;
      case VclParser::K_MPH:
        return Unit::kMph;
      case VclParser::K_DEG:
        return Unit::kDeg;
      case VclParser::K_RAD:
        return Unit::kRad;
      case VclParser::K_SEC:
        return Unit::kSec;
      case VclParser::K_MIN:
        return Unit::kMin;
      case VclParser::K_FT:
        return Unit::kFt;
      default:
        return Unit::kM;
    }
  }

  // expr : (PLUS | MINUS)* operand (binop (PLUS | MINUS)* operand)* ;
  //        operand : NUMBER | IDENT | LPAREN expr RPAREN
  // Precedence climbing over the flat children: * and / bind tighter than + and -, both left to
  // right; signs bind tightest.
  Expr expr(ParserRuleContext* ctx) {
    expect_rule(ctx, VclParser::RuleExpr);
    std::size_t i = 0;
    return binary(ctx, i, 1);
  }

  static int precedence(std::size_t token) {
    switch (token) {
      case VclParser::PLUS:
      case VclParser::MINUS:
        return 1;
      case VclParser::STAR:
      case VclParser::SLASH:
        return 2;
      default:
        return 0;
    }
  }

  Expr binary(ParserRuleContext* ctx, std::size_t& i, int min_precedence) {
    Expr lhs = signed_operand(ctx, i);
    // After an operand the next child, if any, is a binary operator.
    while (i < ctx->children.size()) {
      Token* op = token_at(ctx, i);
      const int p = precedence(op->getType());
      if (p < min_precedence) break;
      ++i;
      Expr rhs = binary(ctx, i, p + 1);
      Expr e;
      switch (op->getType()) {
        case VclParser::PLUS:
          e.kind = Expr::Kind::kAdd;
          break;
        case VclParser::MINUS:
          e.kind = Expr::Kind::kSub;
          break;
        case VclParser::STAR:
          e.kind = Expr::Kind::kMul;
          break;
        default:
          e.kind = Expr::Kind::kDiv;
          break;
      }
      e.span = p == 1 ? lhs.span : span_of(op);
      e.operands.push_back(std::move(lhs));
      e.operands.push_back(std::move(rhs));
      lhs = std::move(e);
    }
    return lhs;
  }

  // (PLUS | MINUS)* (NUMBER | IDENT | LPAREN expr RPAREN), starting at child i; i ends past it.
  Expr signed_operand(ParserRuleContext* ctx, std::size_t& i) {
    const std::size_t signs_begin = i;
    while (precedence(token_at(ctx, i)->getType()) == 1) ++i;
    const std::size_t signs_end = i;
    Token* t = token_at(ctx, i);
    Expr e;
    switch (t->getType()) {
      case VclParser::NUMBER:
        e.number = parse_number(text_of(t));
        i += 1;
        break;
      case VclParser::IDENT:
        e.kind = Expr::Kind::kName;
        e.name = std::string(text_of(t));
        i += 1;
        break;
      default:  // LPAREN expr RPAREN
        e = expr(rule_at(ctx, i + 1));
        i += 3;
        break;
    }
    e.span = span_of(t);
    // Signs apply innermost first: - + - 1 is -(+(-(1))).
    for (std::size_t k = signs_end; k-- > signs_begin;) {
      Token* sign = token_at(ctx, k);
      if (sign->getType() == VclParser::MINUS && e.kind == Expr::Kind::kNumber) {
        e.number = -e.number;  // a negative literal needs no node of its own
      } else if (sign->getType() == VclParser::MINUS) {
        Expr neg;
        neg.kind = Expr::Kind::kNeg;
        neg.operands.push_back(std::move(e));
        e = std::move(neg);
      }
      e.span = span_of(sign);
    }
    return e;
  }

  static double parse_number(std::string_view text) {
    double v = 0;
    // The lexer admits only valid literals; out-of-range ones become +-inf and are rejected
    // by the checker as "too large".
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (ec == std::errc::result_out_of_range) return std::numeric_limits<double>::infinity();
    (void)ptr;
    return v;
  }

  const std::string& file_;
  std::vector<Diagnostic>& diagnostics_;
  std::string_view text_;
  bool ascii_;
  std::string scratch_;
};

}  // namespace

void convert_chunk(VclParser::ChunkContext* tree, const std::string& file,
                   std::vector<Diagnostic>& diagnostics, std::string_view text, bool ascii,
                   std::vector<Statement>& out) {
  Converter(file, diagnostics, text, ascii).chunk(tree, out);
}

}  // namespace fms::compiler::frontend
