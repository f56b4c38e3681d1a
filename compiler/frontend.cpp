// The front end: pre-scan (UTF-8, chunking, nesting guards) -> ANTLR lexer and parser per
// chunk -> our AST. Syntax errors are reported in person-readable form, every one in the file,
// with recovery at statement level (clox's panic mode / synchronize).
#include "frontend.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>

#include "VclLexer.h"
#include "VclParser.h"

namespace fms::compiler {
namespace {

using vcl::gen::VclLexer;
using vcl::gen::VclParser;

// ---- keywords ------------------------------------------------------------------------------

struct Keyword {
  std::string_view lower;  // how it is looked up
  const char* spelling;    // how messages write it
  std::size_t token;
};

const Keyword kKeywords[] = {
    {"takeoffto", "TakeoffTo", VclParser::K_TAKEOFFTO},
    {"hover", "Hover", VclParser::K_HOVER},
    {"flyto", "FlyTo", VclParser::K_FLYTO},
    {"moveto", "MoveTo", VclParser::K_MOVETO},
    {"banktoturn", "BankToTurn", VclParser::K_BANKTOTURN},
    {"land", "Land", VclParser::K_LAND},
    {"abs", "abs", VclParser::K_ABS},
    {"rel", "rel", VclParser::K_REL},
    {"heading", "heading=", VclParser::K_HEADING},
    {"autoheading", "autoheading", VclParser::K_AUTOHEADING},
    {"vel", "vel", VclParser::K_VEL},
    {"radius", "radius", VclParser::K_RADIUS},
    {"passby", "passby", VclParser::K_PASSBY},
    {"stopover", "stopover", VclParser::K_STOPOVER},
    {"deg", "deg", VclParser::K_DEG},
    {"rad", "rad", VclParser::K_RAD},
    {"sec", "sec", VclParser::K_SEC},
    {"min", "min", VclParser::K_MIN},
    {"mps", "mps", VclParser::K_MPS},
    {"kmps", "kmps", VclParser::K_KMPS},
    {"kmph", "kmph", VclParser::K_KMPH},
    {"fps", "fps", VclParser::K_FPS},
    {"knots", "knots", VclParser::K_KNOTS},
    {"mph", "mph", VclParser::K_MPH},
    {"m", "m", VclParser::K_M},
    {"ft", "ft", VclParser::K_FT},
    {"const", "const", VclParser::K_CONST},
    {"waypoint", "waypoint", VclParser::K_WAYPOINT},
    {"repeat", "repeat", VclParser::K_REPEAT},
};
constexpr std::size_t kLongestKeyword = 11;

std::size_t keyword_token(std::string_view word) {
  if (word.size() > kLongestKeyword) return 0;
  char lower[kLongestKeyword];
  for (std::size_t i = 0; i < word.size(); ++i) {
    const char c = word[i];
    lower[i] = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  }
  const std::string_view key(lower, word.size());
  for (const Keyword& k : kKeywords) {
    if (key == k.lower) return k.token;
  }
  return 0;
}

const Keyword* keyword_by_token(std::size_t token) {
  for (const Keyword& k : kKeywords) {
    if (k.token == token) return &k;
  }
  return nullptr;
}

// Tokens carry the blanks that follow them (see the lexer in Vcl.g4); this is their text.
std::string_view trim_blanks(std::string_view s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\f'))
    s.remove_suffix(1);
  return s;
}
std::string token_text(antlr4::Token* t) {
  return std::string(trim_blanks(t->getText()));
}

// ---- pre-scan ------------------------------------------------------------------------------

constexpr std::size_t kMaxLineBytes = 4096;
constexpr int kMaxParenDepth = 64;
constexpr int kMaxBraceDepth = 32;
constexpr std::size_t kChunkTargetBytes = 4 * 1024;

struct ChunkSpan {
  std::size_t begin = 0, end = 0;  // byte offsets into the (sanitised) text
  std::uint32_t first_line = 1;
};

std::uint32_t column_of(std::string_view text, std::size_t line_begin, std::size_t at) {
  std::uint32_t col = 1;
  for (std::size_t i = line_begin; i < at && i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) ++col;
  }
  return col;
}

// Length of the valid UTF-8 sequence at s[i], or 0 if the bytes there are not valid UTF-8.
std::size_t utf8_sequence_length(std::string_view s, std::size_t i) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if ((b0 & 0xE0) == 0xC0) {
    n = 2;
    cp = b0 & 0x1F;
  } else if ((b0 & 0xF0) == 0xE0) {
    n = 3;
    cp = b0 & 0x0F;
  } else if ((b0 & 0xF8) == 0xF0) {
    n = 4;
    cp = b0 & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  static constexpr std::uint32_t kMinForLength[5] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMinForLength[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

// Where the next thing after blanks, line breaks and comments starts (text.size() if none).
std::size_t next_significant(std::string_view text, std::size_t i) {
  while (i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\f' || c == '\r' || c == '\n') {
      ++i;
    } else if (c == '#' || (c == '/' && i + 1 < text.size() && text[i + 1] == '/')) {
      i = std::min(text.find('\n', i), text.size());
    } else {
      return i;
    }
  }
  return text.size();
}

// Validates UTF-8, guards the parser's recursion (line length, nesting), and cuts the text
// into chunks at top-level line breaks. Offending regions are blanked (line breaks kept, so
// positions stay true) after their error is reported. Returns the text the parser sees.
struct PreScan {
  std::string_view text;
  std::string sanitised;  // used only when something had to be changed
  std::vector<ChunkSpan> chunks;
  std::vector<Diagnostic> diagnostics;
};

void pre_scan(std::string_view source, const std::string& file, PreScan& out) {
  auto error = [&](std::uint32_t line, std::uint32_t col, std::string message) {
    out.diagnostics.push_back({file, line, col, Severity::kError, std::move(message)});
  };

  // A UTF-8 byte order mark, as some editors write, is not part of the mission.
  if (source.substr(0, 3) == "\xEF\xBB\xBF") {
    out.sanitised.assign(source);
    out.sanitised.replace(0, 3, " ");
    source = out.sanitised;
  }

  // Pass 1: UTF-8. Invalid bytes become '?' so the parser reports them as stray characters.
  bool ascii = true;
  for (char c : source) {
    if (static_cast<unsigned char>(c) >= 0x80) {
      ascii = false;
      break;
    }
  }
  std::string_view text = source;
  if (!ascii) {
    std::uint32_t line = 1;
    std::size_t line_begin = 0;
    std::size_t reported = 0;
    for (std::size_t i = 0; i < source.size();) {
      if (source[i] == '\n') {
        ++line;
        line_begin = i + 1;
      }
      const std::size_t n = utf8_sequence_length(source, i);
      if (n == 0) {
        if (out.sanitised.empty()) out.sanitised.assign(source);
        if (reported++ < 10) {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(source[i]));
          error(line, column_of(source, line_begin, i),
                std::string("invalid UTF-8 byte ") + hex + "; VCL files are UTF-8 text");
        }
        out.sanitised[i] = '?';
        ++i;
      } else {
        i += n;
      }
    }
    if (!out.sanitised.empty()) text = out.sanitised;
  }

  // Pass 2: structure. A top-level statement region runs from one brace-depth-0 line break
  // to the next; a guard violation blanks its whole region.
  int brace_depth = 0;
  std::uint32_t line = 1;
  std::size_t line_begin = 0;
  std::size_t region_begin = 0;
  bool region_bad = false;
  ChunkSpan current{0, 0, 1};
  std::size_t no_cut_before = 0;
  std::vector<std::pair<std::size_t, std::size_t>> blank;  // [begin, end) byte ranges

  auto close_region = [&](std::size_t end) {
    if (region_bad) blank.emplace_back(region_begin, end);
    region_bad = false;
    region_begin = end;
  };

  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    // One line at a time.
    const std::size_t eol_pos = text.find('\n', i);
    const std::size_t eol = eol_pos == std::string_view::npos ? n : eol_pos;
    if (eol - i > kMaxLineBytes && !region_bad) {
      error(line, 1,
            "line is longer than " + std::to_string(kMaxLineBytes) +
                " bytes; split it into statements");
      region_bad = true;
    }
    int paren_depth = 0;
    for (std::size_t k = i; k < eol; ++k) {
      const char c = text[k];
      if (c == '#' || (c == '/' && k + 1 < eol && text[k + 1] == '/')) break;  // comment
      if (c == '(') {
        if (++paren_depth > kMaxParenDepth && !region_bad) {
          error(line, column_of(text, line_begin, k),
                "parentheses nested deeper than " + std::to_string(kMaxParenDepth));
          region_bad = true;
        }
      } else if (c == ')') {
        paren_depth = std::max(0, paren_depth - 1);
      } else if (c == '{') {
        if (++brace_depth > kMaxBraceDepth && !region_bad) {
          error(line, column_of(text, line_begin, k),
                "blocks nested deeper than " + std::to_string(kMaxBraceDepth));
          region_bad = true;
        }
      } else if (c == '}') {
        brace_depth = std::max(0, brace_depth - 1);
      }
    }
    i = eol == n ? n : eol + 1;
    ++line;
    line_begin = i;
    if (brace_depth == 0) {
      close_region(i);
      bool cut = i == n;
      if (!cut && i - current.begin >= kChunkTargetBytes && i >= no_cut_before) {
        // A repeat's block may open lines after its head (repeat N NEWLINE* block): never
        // cut between them. Remember the '{', so blank lines before it are not rescanned.
        const std::size_t next = next_significant(text, i);
        if (next < n && text[next] == '{') {
          no_cut_before = next;
        } else {
          cut = true;
        }
      }
      if (cut) {
        current.end = i;
        out.chunks.push_back(current);
        current = {i, i, line};
      }
    }
  }
  if (region_begin < n) close_region(n);
  if (current.begin < n) {
    current.end = n;
    out.chunks.push_back(current);
  }
  if (!blank.empty()) {
    if (out.sanitised.empty()) out.sanitised.assign(text);
    for (const auto& [b, e] : blank) {
      for (std::size_t k = b; k < e; ++k) {
        if (out.sanitised[k] != '\n') out.sanitised[k] = ' ';
      }
    }
    text = out.sanitised;
  }
  out.text = text;
}

// ---- lexer ---------------------------------------------------------------------------------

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

// ---- syntax errors -------------------------------------------------------------------------

using antlr4::Token;
using antlr4::misc::IntervalSet;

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

  const std::string& file_;
  std::vector<Diagnostic>& out_;
};

// ---- parse tree -> AST ---------------------------------------------------------------------

// Positional access: a statement that parsed without an exception has exactly the shape its
// rule spells out (every error unwinds to the statement), so children are taken by index and
// static_cast. The generated accessors would dynamic_cast every child on every call, which
// cost a third of the compile time.
using antlr4::ParserRuleContext;
using antlr4::tree::ParseTree;
using antlr4::tree::TerminalNode;

ParserRuleContext* rule_at(ParseTree* ctx, std::size_t i) {
  return static_cast<ParserRuleContext*>(ctx->children[i]);
}
Token* token_at(ParseTree* ctx, std::size_t i) {
  return static_cast<TerminalNode*>(ctx->children[i])->getSymbol();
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
      if (need_separator) {
        error(span_of(child),
              "expected a newline or ';' before " + token_display(child->getStart()));
      }
      need_separator = true;
      if (child->exception) {
        // Already reported; the placeholder tells the checker that the flight state is now
        // uncertain, so it does not pile consequential errors on the syntax error.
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
    if (cmd.autoheading || cmd.heading) {
      error(span_of(h), cmd.heading ? "heading= is given twice"
                                    : "autoheading and heading= exclude each other");
      return;
    }
    cmd.heading = quantity(h, 2);
  }

  // coord : LPAREN expr COMMA expr COMMA expr RPAREN | IDENT ;
  Coord coord(ParserRuleContext* ctx) {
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

ChunkAst parse_chunk(std::string_view text, std::uint32_t first_line, const std::string& file) {
  ChunkAst result;
  const bool ascii = std::all_of(text.begin(), text.end(),
                                 [](char c) { return static_cast<unsigned char>(c) < 0x80; });
  antlr4::ANTLRInputStream input(text.data(), text.size());
  KeywordLexer lexer(&input, text, ascii);
  lexer.removeErrorListeners();
  lexer.setLine(first_line);
  LexedTokenStream tokens(&lexer);
  TunedParser parser(&tokens);
  parser.removeErrorListeners();
  parser.setErrorHandler(std::make_shared<VclErrorStrategy>(file, result.diagnostics));
  VclParser::ChunkContext* tree = nullptr;
  try {
    tree = parser.chunk();
  } catch (const std::exception& e) {
    // The strategy never lets an error escape the chunk; if one does, say so, do not crash.
    result.diagnostics.push_back(
        {file, first_line, 1, Severity::kError, std::string("internal parser error: ") + e.what()});
    return result;
  }
  Converter(file, result.diagnostics, text, ascii).chunk(tree, result.statements);
  return result;
}

}  // namespace

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string nearest_keyword(std::string_view word) {
  if (word.size() < 3 || word.size() > 16) return {};
  std::string best;
  std::size_t best_d = 3;
  for (const Keyword& k : kKeywords) {
    const std::string_view spelling = k.token == VclParser::K_HEADING ? "heading" : k.spelling;
    if (spelling.size() < 3) continue;
    const std::size_t d = edit_distance(word, spelling);
    if (d < best_d && d < spelling.size() / 2 + 1) {
      best_d = d;
      best = k.spelling;
    }
  }
  return best;
}

void parse(std::string_view source, const std::string& file_name, unsigned threads,
           const std::function<void(ChunkAst&&)>& on_chunk) {
  PreScan scan;
  pre_scan(source, file_name, scan);
  if (!scan.diagnostics.empty()) {
    ChunkAst pre;
    pre.diagnostics = std::move(scan.diagnostics);
    on_chunk(std::move(pre));
  }
  const std::size_t n = scan.chunks.size();
  if (threads == 0) threads = std::clamp(std::thread::hardware_concurrency(), 1u, 2u);
  if (n <= 1 || threads <= 1) {
    for (const ChunkSpan& c : scan.chunks) {
      on_chunk(parse_chunk(scan.text.substr(c.begin, c.end - c.begin), c.first_line, file_name));
    }
    return;
  }

  // Workers parse ahead of the consumer by at most `window` chunks, so memory stays bounded.
  const std::size_t window = 4 * threads;
  std::vector<std::optional<ChunkAst>> slots(n);
  std::mutex mu;
  std::condition_variable produced, consumed;
  std::size_t next_to_parse = 0;
  std::size_t next_to_consume = 0;
  auto worker = [&] {
    for (;;) {
      std::size_t i = 0;
      {
        std::unique_lock lock(mu);
        consumed.wait(
            lock, [&] { return next_to_parse >= n || next_to_parse < next_to_consume + window; });
        if (next_to_parse >= n) return;
        i = next_to_parse++;
      }
      const ChunkSpan& c = scan.chunks[i];
      ChunkAst ast =
          parse_chunk(scan.text.substr(c.begin, c.end - c.begin), c.first_line, file_name);
      {
        std::lock_guard lock(mu);
        slots[i] = std::move(ast);
      }
      produced.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (std::size_t i = 0; i < n; ++i) {
    ChunkAst ast;
    {
      std::unique_lock lock(mu);
      produced.wait(lock, [&] { return slots[i].has_value(); });
      ast = std::move(*slots[i]);
      slots[i].reset();
      next_to_consume = i + 1;
    }
    consumed.notify_all();
    on_chunk(std::move(ast));
  }
  for (std::thread& t : pool) t.join();
}

}  // namespace fms::compiler
