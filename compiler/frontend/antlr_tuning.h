// Everything this front end changes in how the ANTLR 4.9 C++ runtime lexes and parses, in one
// place: each class below overrides a runtime method whose body it relies on (see the comments).
// They were written against the 4.9 runtime (Debian 12) and the 4.7.2 tool; the build refuses
// other versions (grammar/CMakeLists.txt) and check_antlr_runtime() checks the runtime that is
// actually loaded. tests/compiler/differential_test.cpp compares them with the stock runtime.
// Internal to the front end: included by frontend.cpp and that test only.
#pragma once

#include <array>
#include <cstdint>
#include <iterator>
#include <memory>
#include <string_view>
#include <vector>

#include "VclLexer.h"
#include "VclParser.h"
#include "compiler/frontend/keywords.h"

namespace fms::compiler::frontend {

using vcl::gen::VclLexer;
using vcl::gen::VclParser;

// The ANTLR 4.9 runtime guards every DFA edge lookup with one process-wide lock, which makes
// two lexing threads slower than one. Each front-end thread therefore gets its own lexer DFA,
// plus a dense, lock-free table of the edges it has already taken; misses fall through to the
// runtime, which builds the DFA exactly as usual.
struct ThreadLexerCache {
  std::vector<antlr4::dfa::DFA> dfa;
  antlr4::atn::PredictionContextCache contexts;
  std::vector<std::array<antlr4::dfa::DFAState*, 128>> edges;  // by DFA state number

  explicit ThreadLexerCache(const antlr4::atn::ATN& atn) {
    dfa.reserve(atn.getNumberOfDecisions());
    for (std::size_t i = 0; i < atn.getNumberOfDecisions(); ++i) {
      dfa.emplace_back(atn.getDecisionState(i), i);
    }
  }
};

class CachedLexerSimulator : public antlr4::atn::LexerATNSimulator {
 public:
  CachedLexerSimulator(antlr4::Lexer* lexer, ThreadLexerCache& cache)
      : LexerATNSimulator(lexer, lexer->getATN(), cache.dfa, cache.contexts), cache_(cache) {}

 protected:
  antlr4::dfa::DFAState* getExistingTargetState(antlr4::dfa::DFAState* s, size_t t) override {
    if (t >= 128 || s->stateNumber < 0) return LexerATNSimulator::getExistingTargetState(s, t);
    const auto state = static_cast<std::size_t>(s->stateNumber);
    if (state < cache_.edges.size()) {
      if (antlr4::dfa::DFAState* hit = cache_.edges[state][t]) return hit;
    }
    antlr4::dfa::DFAState* target = LexerATNSimulator::getExistingTargetState(s, t);
    if (target) {
      if (state >= cache_.edges.size()) cache_.edges.resize(state + 1, {});
      cache_.edges[state][t] = target;
    }
    return target;
  }

 private:
  ThreadLexerCache& cache_;
};

// ANTLR 4.9's CommonToken constructor asks the lexer for its line and column through two
// dynamic_casts, which CommonTokenFactory then overwrites. This token takes its position from
// the factory as given. (Reusing freed tokens from a per-thread list saved 8% of the
// instructions but no measurable time, so tokens stay plain heap objects.)
class PositionedToken final : public antlr4::CommonToken {
 public:
  PositionedToken(std::pair<antlr4::TokenSource*, antlr4::CharStream*> source, std::size_t type,
                  std::size_t channel, std::size_t start, std::size_t stop, std::size_t line,
                  std::size_t column)
      : CommonToken(type) {
    _source = source;
    _channel = channel;
    _start = start;
    _stop = stop;
    _line = line;
    _charPositionInLine = column;
  }
};

class PositionedTokenFactory final : public antlr4::TokenFactory<antlr4::CommonToken> {
 public:
  std::unique_ptr<antlr4::CommonToken> create(
      std::pair<antlr4::TokenSource*, antlr4::CharStream*> source, std::size_t type,
      const std::string& text, std::size_t channel, std::size_t start, std::size_t stop,
      std::size_t line, std::size_t column) override {
    auto t = std::make_unique<PositionedToken>(source, type, channel, start, stop, line, column);
    if (!text.empty()) t->setText(text);  // the error strategy's "<missing ...>" tokens
    return t;
  }
  std::unique_ptr<antlr4::CommonToken> create(std::size_t type, const std::string& text) override {
    return std::make_unique<antlr4::CommonToken>(type, text);
  }
};

// The generated lexer with keywords folded in: one IDENT rule keeps its DFA small; an IDENT
// whose lower-cased text is a keyword is retyped here.
class KeywordLexer : public VclLexer {
 public:
  KeywordLexer(antlr4::CharStream* input, std::string_view text, bool ascii)
      : VclLexer(input), text_(text), ascii_(ascii) {
    thread_local ThreadLexerCache cache(getATN());
    delete _interpreter;  // the generated one shares the process-wide DFA
    simulator_ = new CachedLexerSimulator(this, cache);
    _interpreter = simulator_;
    setTokenFactory(&factory_);
  }

  // Lexer::nextToken, with the simulator held by its type: the runtime's version looks it up
  // through a dynamic_cast three times per token. The input is an ANTLRInputStream, whose
  // mark/release do nothing, so they are left out.
  std::unique_ptr<antlr4::Token> nextToken() override {
    for (;;) {
      if (hitEOF) {
        emitEOF();
        return std::move(token);
      }
      token.reset();
      channel = antlr4::Token::DEFAULT_CHANNEL;
      tokenStartCharIndex = _input->index();
      tokenStartCharPositionInLine = simulator_->getCharPositionInLine();
      tokenStartLine = simulator_->getLine();
      _text.clear();
      do {
        type = antlr4::Token::INVALID_TYPE;
        std::size_t matched = 0;
        try {
          matched = simulator_->match(_input, mode);
        } catch (antlr4::LexerNoViableAltException& e) {
          notifyListeners(e);
          recover(e);
          matched = SKIP;
        }
        if (_input->LA(1) == antlr4::Token::EOF) hitEOF = true;
        if (type == antlr4::Token::INVALID_TYPE) type = matched;
      } while (type == MORE);
      if (type == SKIP) continue;
      if (!token) emit();
      retype_keyword(static_cast<antlr4::CommonToken&>(*token));
      return std::move(token);
    }
  }

 private:
  void retype_keyword(antlr4::CommonToken& t) const {
    if (t.getType() != IDENT) return;
    std::size_t kw = 0;
    if (ascii_) {
      // Token indices count code points; in ASCII text they are byte offsets.
      const std::size_t start = t.getStartIndex();
      kw = keyword_token(trim_blanks(text_.substr(start, t.getStopIndex() + 1 - start)));
    } else {
      kw = keyword_token(trim_blanks(t.getText()));
    }
    if (kw != 0) t.setType(kw);
  }

  std::string_view text_;
  bool ascii_;
  CachedLexerSimulator* simulator_ = nullptr;  // owned by Lexer::_interpreter
  PositionedTokenFactory factory_;
};

// BufferedTokenStream::fetch, less its dynamic_cast<WritableToken*> per token: every token
// this front end's lexer makes is a CommonToken.
class LexedTokenStream final : public antlr4::CommonTokenStream {
 public:
  using CommonTokenStream::CommonTokenStream;

 protected:
  std::size_t fetch(std::size_t n) override {
    if (_fetchedEOF) return 0;
    for (std::size_t i = 0; i < n;) {
      std::unique_ptr<antlr4::Token> t = _tokenSource->nextToken();
      static_cast<antlr4::CommonToken*>(t.get())->setTokenIndex(_tokens.size());
      _tokens.push_back(std::move(t));
      ++i;
      if (_tokens.back()->getType() == antlr4::Token::EOF) {
        _fetchedEOF = true;
        return i;
      }
    }
    return n;
  }
};

// The generated parser, with two costs of ANTLR 4.9 taken out of every rule invocation: the
// dynamic_cast that finds the parent context (in a generated parser it is always a
// ParserRuleContext), and the growth of each context's child vector one doubling at a time
// (each rule's usual child count is known from the grammar).
class TunedParser final : public VclParser {
 public:
  using VclParser::VclParser;

  void enterRule(antlr4::ParserRuleContext* ctx, std::size_t state, std::size_t rule) override {
    if (rule < std::size(kChildrenReserved) && kChildrenReserved[rule] > 1)
      ctx->children.reserve(kChildrenReserved[rule]);
    VclParser::enterRule(ctx, state, rule);
  }

 protected:
  void addContextToParseTree() override {
    if (auto* parent = static_cast<antlr4::ParserRuleContext*>(_ctx->parent))
      parent->addChild(_ctx);
  }

 private:
  // By rule index (VclParser::Rule*): the children of the rule's common form in Vcl.g4.
  static constexpr std::uint8_t kChildrenReserved[] = {
      0, 1, 4, 4, 4, 0,  // chunk statement constDecl waypointDecl repeatBlock block
      3, 6, 6, 5, 4, 1,  // takeoffTo hover flyTo moveTo bankToTurn land
      1, 1, 3, 7, 4, 3,  // flyOption moveOption bankOption coord headingSpec velocitySpec
      2};                // expr (a literal, often signed)
  static_assert(std::size(kChildrenReserved) == VclParser::RuleExpr + 1);
};

}  // namespace fms::compiler::frontend
