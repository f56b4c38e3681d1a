#include "compiler/frontend/syntax_errors.h"

#include <algorithm>
#include <initializer_list>

#include "VclParser.h"
#include "compiler/frontend.h"
#include "compiler/frontend/keywords.h"

namespace fms::compiler::frontend {

using antlr4::Token;
using antlr4::misc::IntervalSet;
using vcl::gen::VclParser;

std::string token_display(Token* t) {
  switch (t->getType()) {
    case Token::EOF:
      return "end of file";
    case VclParser::NEWLINE:
      return "end of line";
    default:
      break;
  }
  std::string text = token_text(t);
  if (text.size() > 24) text = text.substr(0, 21) + "...";
  return "'" + text + "'";
}

namespace {

struct TokenGroup {
  std::initializer_list<std::size_t> tokens;
  const char* description;
};

const TokenGroup kGroups[] = {
    {{VclParser::K_MPS, VclParser::K_KMPS, VclParser::K_KMPH, VclParser::K_FPS, VclParser::K_KNOTS,
      VclParser::K_MPH},
     "a velocity unit (mps, kmps, kmph, fps, knots, mph)"},
    {{VclParser::K_DEG, VclParser::K_RAD}, "an angle unit (deg, rad)"},
    {{VclParser::K_SEC, VclParser::K_MIN}, "a duration unit (sec, min)"},
    {{VclParser::K_M, VclParser::K_FT}, "a length unit (m, ft)"},
    {{VclParser::K_ABS, VclParser::K_REL}, "a frame (abs, rel)"},
    {{VclParser::K_TAKEOFFTO, VclParser::K_HOVER, VclParser::K_FLYTO, VclParser::K_MOVETO,
      VclParser::K_BANKTOTURN, VclParser::K_LAND, VclParser::K_CONST, VclParser::K_WAYPOINT,
      VclParser::K_REPEAT},
     "a command (TakeoffTo, Hover, FlyTo, MoveTo, BankToTurn, Land, const, waypoint, repeat)"},
    {{VclParser::NUMBER, VclParser::LPAREN, VclParser::MINUS}, "a number"},
    {{VclParser::NEWLINE, VclParser::SEMI}, "the end of the statement"},
};

std::string simple_token_name(std::size_t type) {
  if (const Keyword* k = keyword_by_token(type)) return std::string("'") + k->spelling + "'";
  switch (type) {
    case Token::EOF:
      return "end of file";
    case VclParser::NUMBER:
      return "a number";
    case VclParser::IDENT:
      return "a name";
    case VclParser::NEWLINE:
      return "end of line";
    case VclParser::LPAREN:
      return "'('";
    case VclParser::RPAREN:
      return "')'";
    case VclParser::LBRACE:
      return "'{'";
    case VclParser::RBRACE:
      return "'}'";
    case VclParser::COMMA:
      return "','";
    case VclParser::SEMI:
      return "';'";
    case VclParser::ASSIGN:
      return "'='";
    default:
      return "";
  }
}

// "a frame (abs, rel)", "')' or ','", ...: what the parser would have accepted, in words.
std::string describe_expected(const IntervalSet& expected_in, std::size_t rule,
                              const std::string& value_phrase = "a number") {
  IntervalSet expected = expected_in;
  std::vector<std::string> parts;
  if (rule == VclParser::RuleCoord &&
      expected.contains(static_cast<std::size_t>(VclParser::LPAREN))) {
    return "a coordinate: (x, y, z) or a waypoint name";
  }
  const bool value_expected = expected.contains(static_cast<std::size_t>(VclParser::NUMBER));
  if (value_expected) {
    parts.push_back(value_phrase);
    for (std::size_t t : {VclParser::NUMBER, VclParser::LPAREN, VclParser::MINUS, VclParser::PLUS,
                          VclParser::IDENT}) {
      expected.remove(t);
    }
  }
  for (const TokenGroup& g : kGroups) {
    bool all = true;
    for (std::size_t t : g.tokens) all = all && expected.contains(t);
    if (!all) continue;
    parts.push_back(g.description);
    for (std::size_t t : g.tokens) expected.remove(t);
  }
  // Operators could always continue an expression; naming them only adds noise.
  const bool only_operators_left = [&] {
    for (std::size_t t : expected.toList()) {
      if (t != VclParser::PLUS && t != VclParser::MINUS && t != VclParser::STAR &&
          t != VclParser::SLASH) {
        return false;
      }
    }
    return true;
  }();
  if (!only_operators_left || parts.empty()) {
    for (std::size_t t : expected.toList()) {
      if (!parts.empty() && (t == VclParser::PLUS || t == VclParser::MINUS ||
                             t == VclParser::STAR || t == VclParser::SLASH)) {
        continue;
      }
      std::string name = simple_token_name(t);
      if (name.empty() && (t == VclParser::PLUS || t == VclParser::MINUS || t == VclParser::STAR ||
                           t == VclParser::SLASH)) {
        name = "an operator";
      }
      if (!name.empty() && std::find(parts.begin(), parts.end(), name) == parts.end()) {
        parts.push_back(name);
      }
    }
  }
  if (parts.empty()) return "something else";
  std::string out = parts[0];
  for (std::size_t i = 1; i < parts.size(); ++i) {
    out += (i + 1 == parts.size()) ? " or " : ", ";
    out += parts[i];
  }
  return out;
}

// The options each command takes, for messages about a stray word after a command.
const char* command_options(std::size_t keyword) {
  switch (keyword) {
    case VclParser::K_TAKEOFFTO:
      return "TakeoffTo takes a coordinate and a frame only";
    case VclParser::K_HOVER:
      return "Hover takes a coordinate, a frame, optional heading= and a duration";
    case VclParser::K_FLYTO:
      return "FlyTo's options are vel, passby, stopover, autoheading, heading=";
    case VclParser::K_MOVETO:
      return "MoveTo's options are vel, autoheading, heading=";
    case VclParser::K_BANKTOTURN:
      return "BankToTurn's options are radius and vel";
    case VclParser::K_LAND:
      return "Land takes no operands";
    default:
      return nullptr;
  }
}

// What kind of value the innermost enclosing operand rule wants, for "expected a number".
std::string value_phrase(antlr4::RuleContext* ctx) {
  for (; ctx; ctx = dynamic_cast<antlr4::RuleContext*>(ctx->parent)) {
    switch (ctx->getRuleIndex()) {
      case VclParser::RuleHover:
        return "a duration (e.g. '30 sec')";
      case VclParser::RuleBankToTurn:
      case VclParser::RuleHeadingSpec:
        return "an angle (e.g. '90 deg')";
      case VclParser::RuleVelocitySpec:
        return "a velocity (e.g. '5 mps')";
      case VclParser::RuleBankOption:
        return "a radius (e.g. '20 m') or a velocity (e.g. '5 mps')";
      case VclParser::RuleRepeatBlock:
        return "a repeat count";
      case VclParser::RuleCoord:
        return "a coordinate value (m)";
      case VclParser::RuleExpr:
        continue;
      default:
        return "a number";
    }
  }
  return "a number";
}

class VclErrorStrategy : public antlr4::DefaultErrorStrategy {
 public:
  VclErrorStrategy(const std::string& file, std::vector<Diagnostic>& out)
      : file_(file), out_(out) {}

  // No inline single-token repair: one clear message per mistake, recovery at statement level.
  Token* recoverInline(antlr4::Parser* parser) override {
    throw antlr4::InputMismatchException(parser);
  }

  // Statement lists resynchronise in place (skip to something that can start a statement);
  // everywhere else the error unwinds to the enclosing statement.
  void sync(antlr4::Parser* parser) override {
    const std::size_t rule = parser->getContext()->getRuleIndex();
    if (rule != VclParser::RuleChunk && rule != VclParser::RuleBlock) return;
    antlr4::TokenStream* tokens = parser->getTokenStream();
    // The common case without computing follow sets: a token that may start a list item.
    switch (tokens->LA(1)) {
      case VclParser::K_TAKEOFFTO:
      case VclParser::K_HOVER:
      case VclParser::K_FLYTO:
      case VclParser::K_MOVETO:
      case VclParser::K_BANKTOTURN:
      case VclParser::K_LAND:
      case VclParser::K_CONST:
      case VclParser::K_WAYPOINT:
      case VclParser::K_REPEAT:
      case VclParser::NEWLINE:
      case VclParser::SEMI:
        return;
      default:
        break;
    }
    const IntervalSet expected = parser->getExpectedTokens();
    if (expected.contains(tokens->LA(1))) return;
    if (!inErrorRecoveryMode(parser)) {
      beginErrorCondition(parser);
      report_stray(parser, expected);
    }
    while (tokens->LA(1) != Token::EOF && !expected.contains(tokens->LA(1))) parser->consume();
  }

  void recover(antlr4::Parser* parser, std::exception_ptr e) override {
    if (parser->getContext()->getRuleIndex() != VclParser::RuleStatement) std::rethrow_exception(e);
    // Panic mode: skip to the end of this statement; a '{' ... '}' inside it is skipped whole.
    antlr4::TokenStream* tokens = parser->getTokenStream();
    int depth = 0;
    for (;;) {
      const std::size_t la = tokens->LA(1);
      if (la == Token::EOF) break;
      if (depth == 0 && (la == VclParser::NEWLINE || la == VclParser::SEMI)) break;
      if (la == VclParser::RBRACE) {
        if (depth == 0) break;
        --depth;
      } else if (la == VclParser::LBRACE) {
        ++depth;
      }
      parser->consume();
    }
  }

 protected:
  void reportNoViableAlternative(antlr4::Parser* parser,
                                 const antlr4::NoViableAltException& e) override {
    report_at(parser, e.getOffendingToken(), parser->getExpectedTokens());
  }
  void reportInputMismatch(antlr4::Parser* parser,
                           const antlr4::InputMismatchException& e) override {
    report_at(parser, e.getOffendingToken(), e.getExpectedTokens());
  }
  void reportFailedPredicate(antlr4::Parser* parser,
                             const antlr4::FailedPredicateException& e) override {
    report_at(parser, e.getOffendingToken(), parser->getExpectedTokens());
  }
  void reportUnwantedToken(antlr4::Parser* parser) override {
    report_stray(parser, parser->getExpectedTokens());
  }
  void reportMissingToken(antlr4::Parser* parser) override {
    report_at(parser, parser->getCurrentToken(), parser->getExpectedTokens());
  }

 private:
  Token* previous_token(antlr4::Parser* parser, Token* t) {
    auto* tokens = dynamic_cast<antlr4::BufferedTokenStream*>(parser->getTokenStream());
    if (!tokens || t->getTokenIndex() == 0 || t->getTokenIndex() == INVALID_INDEX) return nullptr;
    return tokens->get(t->getTokenIndex() - 1);
  }

  void emit(Token* where, Token* prev, bool after_prev, std::string message) {
    std::uint32_t line = static_cast<std::uint32_t>(where->getLine());
    std::uint32_t col = static_cast<std::uint32_t>(where->getCharPositionInLine()) + 1;
    if (after_prev && prev && prev->getType() != VclParser::NEWLINE) {
      line = static_cast<std::uint32_t>(prev->getLine());
      const std::string text = token_text(prev);
      const auto len = static_cast<std::size_t>(std::count_if(text.begin(), text.end(), [](char c) {
        return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
      }));
      col = static_cast<std::uint32_t>(prev->getCharPositionInLine() + len) + 1;
    }
    out_.push_back({file_, line, col, Severity::kError, std::move(message)});
  }

  // The parser wanted something else at `offending`.
  void report_at(antlr4::Parser* parser, Token* offending, const IntervalSet& expected) {
    const std::size_t rule = parser->getContext()->getRuleIndex();
    Token* prev = previous_token(parser, offending);
    const bool at_end = offending->getType() == VclParser::NEWLINE ||
                        offending->getType() == Token::EOF ||
                        offending->getType() == VclParser::SEMI;
    std::string message;
    if (offending->getType() == VclParser::BAD_CHAR) {
      message = "unexpected character " + token_display(offending);
    } else if (rule == VclParser::RuleBlock && offending->getType() == Token::EOF) {
      message = "expected '}' to close the repeat block";
      if (auto* start = parser->getContext()->getStart()) {
        message += " opened at line " + std::to_string(start->getLine());
      }
    } else {
      message = "expected " + describe_expected(expected, rule, value_phrase(parser->getContext()));
      if (prev && prev->getType() != VclParser::NEWLINE && prev->getType() != VclParser::SEMI) {
        message += " after " + token_display(prev);
      }
      if (!at_end) message += ", found " + token_display(offending);
      if (offending->getType() == VclParser::IDENT) {
        const std::string hint = nearest_keyword(token_text(offending));
        if (!hint.empty()) message += " (did you mean '" + hint + "'?)";
      }
    }
    emit(offending, prev, at_end, std::move(message));
  }

  // A token that cannot start a statement, where a statement or the end of one was expected.
  void report_stray(antlr4::Parser* parser, const IntervalSet& expected) {
    Token* t = parser->getCurrentToken();
    Token* prev = previous_token(parser, t);
    std::string message;
    const bool at_statement_start = !prev || prev->getType() == VclParser::NEWLINE ||
                                    prev->getType() == VclParser::SEMI ||
                                    prev->getType() == VclParser::LBRACE;
    if (t->getType() == VclParser::BAD_CHAR) {
      message = "unexpected character " + token_display(t);
    } else if (t->getType() == Token::EOF &&
               parser->getContext()->getRuleIndex() == VclParser::RuleBlock) {
      message = "expected '}' to close the repeat block opened at line " +
                std::to_string(parser->getContext()->getStart()->getLine()) + ", found end of file";
    } else if (t->getType() == VclParser::RBRACE) {
      message = "unmatched '}'";
    } else if (at_statement_start && t->getType() == VclParser::IDENT) {
      message =
          "unknown command " + token_display(t) +
          "; expected TakeoffTo, Hover, FlyTo, MoveTo, BankToTurn, Land, const, waypoint or repeat";
      const std::string hint = nearest_keyword(token_text(t));
      if (!hint.empty()) message += " (did you mean '" + hint + "'?)";
    } else if (at_statement_start) {
      message = "expected " + describe_expected(expected, VclParser::RuleChunk) + ", found " +
                token_display(t);
    } else {
      message = "unexpected " + token_display(t) + " after " + token_display(prev);
      // Name the options of the command that just ended, when there is one.
      auto* ctx = parser->getContext();
      if (!ctx->children.empty()) {
        if (auto* st = dynamic_cast<VclParser::StatementContext*>(ctx->children.back())) {
          if (const char* opts = command_options(st->getStart()->getType())) {
            message += "; ";
            message += opts;
          }
        }
      }
      if (t->getType() == VclParser::IDENT) {
        const std::string hint = nearest_keyword(token_text(t));
        if (!hint.empty()) message += " (did you mean '" + hint + "'?)";
      } else if (keyword_by_token(t->getType()) && parser->getContext()->children.size() > 0) {
        message += "; put a newline or ';' between statements";
      }
    }
    emit(t, prev, false, std::move(message));
  }

  const std::string file_;  // a copy: callers pass temporaries (the ASan build caught one)
  std::vector<Diagnostic>& out_;
};

}  // namespace

std::shared_ptr<antlr4::ANTLRErrorStrategy> make_error_strategy(const std::string& file,
                                                                std::vector<Diagnostic>& out) {
  return std::make_shared<VclErrorStrategy>(file, out);
}

}  // namespace fms::compiler::frontend
