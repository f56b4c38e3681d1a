// docs/link.md's "Requests and replies", sent to a real server: the doc's example requests
// (```json link-request blocks), in order, over the authenticated link (link::Client) to a
// link::Server with the console's HostService and the real vehicle host behind it, each reply
// compared with the doc's (```json link-reply) by the rules the doc states: the same keys, the
// same fixed values, a placeholder ("<number>", "<string>", ...) only a type. Every op the
// service answers (HostService::ops()) and every link-level op must have an example, and the
// status and event telemetry the doc shows (```json link-telemetry) must have been received.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "link/client.h"
#include "link/server.h"

namespace fl = fms::link;
using nlohmann::json;

namespace {

// The ops the link server answers itself (runtime/link/server.cpp).
const std::vector<std::string> kLinkOps = {"attach", "ping", "take", "release"};

struct Block {
  std::string kind;  // "request", "reply", "telemetry"
  std::string via;   // a request's link: "command" (default) or "telemetry"
  int line = 0;      // of the opening fence, 1-based
  std::string text;
};

// Every fenced block whose info string is "json link-KIND [VIA]".
std::vector<Block> marked_blocks(const std::string& doc) {
  std::vector<Block> blocks;
  std::istringstream in(doc);
  std::string line;
  int n = 0;
  Block* open = nullptr;
  while (std::getline(in, line)) {
    ++n;
    if (open) {
      if (line.starts_with("```"))
        open = nullptr;
      else
        open->text += line + "\n";
      continue;
    }
    static const std::regex kFence("^```json link-(request|reply|telemetry)(?: (\\w+))?\\s*$");
    std::smatch m;
    if (std::regex_match(line, m, kFence)) {
      blocks.push_back({m[1], m[2].matched ? std::string(m[2]) : "command", n, ""});
      open = &blocks.back();
    }
  }
  return blocks;
}

std::string read_doc() {
  std::ifstream in(FMS_SOURCE_DIR "/docs/link.md");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Example {
  Block request, reply;
};

// The request blocks, each with the reply block that follows it; `error` when a request has no
// reply next to it or a block is not JSON.
std::vector<Example> examples(const std::vector<Block>& blocks, std::string& error) {
  std::vector<Example> out;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (!json::accept(blocks[i].text)) {
      error = "docs/link.md:" + std::to_string(blocks[i].line) + ": the block is not JSON";
      return {};
    }
    if (blocks[i].kind == "reply") {
      error = "docs/link.md:" + std::to_string(blocks[i].line) + ": a reply with no request";
      return {};
    }
    if (blocks[i].kind != "request") continue;
    if (i + 1 >= blocks.size() || blocks[i + 1].kind != "reply") {
      error = "docs/link.md:" + std::to_string(blocks[i].line) +
              ": a request not followed by its reply (```json link-reply)";
      return {};
    }
    out.push_back({blocks[i], blocks[i + 1]});
    ++i;
    if (!json::accept(blocks[i].text)) {
      error = "docs/link.md:" + std::to_string(blocks[i].line) + ": the block is not JSON";
      return {};
    }
  }
  return out;
}

std::string quote_regex(const std::string& s) {
  static const std::regex kSpecial(R"([.^$|()\[\]{}*+?\\])");
  return std::regex_replace(s, kSpecial, R"(\$&)");
}

// The documented string as a pattern: "<number>" a decimal number, "<text>" any characters.
bool string_matches(const std::string& want, const std::string& got) {
  if (want.find('<') == std::string::npos) return want == got;
  static const std::regex kHole("<number>|<text>");
  std::string pattern;
  std::size_t at = 0;
  for (auto it = std::sregex_iterator(want.begin(), want.end(), kHole);
       it != std::sregex_iterator(); ++it) {
    pattern += quote_regex(want.substr(at, static_cast<std::size_t>(it->position()) - at));
    pattern += it->str() == "<number>" ? R"(-?[0-9]+(\.[0-9]+)?(e[-+]?[0-9]+)?)" : R"([\s\S]*)";
    at = static_cast<std::size_t>(it->position() + it->length());
  }
  pattern += quote_regex(want.substr(at));
  return std::regex_match(got, std::regex(pattern));
}

// Whether `got` has the structure and fixed values of the documented `want`; `why` names the
// first difference by its path.
bool matches(const json& want, const json& got, const std::string& path, std::string& why) {
  const auto differ = [&](const std::string& what) {
    why = (path.empty() ? "the reply" : path) + ": " + what + " (documented " + want.dump() +
          ", got " + got.dump() + ")";
    return false;
  };
  if (want.is_string()) {
    const std::string w = want.get<std::string>();
    if (w == "<number>") return got.is_number() || differ("not a number");
    if (w == "<string>") return got.is_string() || differ("not a string");
    if (w == "<bool>") return got.is_boolean() || differ("not a boolean");
    if (w == "<array>") return got.is_array() || differ("not an array");
    if (w == "<object>") return got.is_object() || differ("not an object");
    if (w == "<number or null>") return got.is_number() || got.is_null() || differ("not that");
    if (w == "<string or null>") return got.is_string() || got.is_null() || differ("not that");
    if (w == "<object or null>") return got.is_object() || got.is_null() || differ("not that");
    if (w == "<any>") return true;
    if (!got.is_string()) return differ("not a string");
    return string_matches(w, got.get<std::string>()) || differ("another text");
  }
  if (want.is_object()) {
    if (!got.is_object()) return differ("not an object");
    for (const auto& [k, v] : want.items()) {
      if (!got.contains(k)) return differ("no '" + k + "'");
      if (!matches(v, got[k], path + "." + k, why)) return false;
    }
    for (const auto& [k, v] : got.items())
      if (!want.contains(k)) return differ("'" + k + "' is not documented");
    return true;
  }
  if (want.is_array()) {
    if (!got.is_array() || got.size() != want.size()) return differ("another array");
    for (std::size_t i = 0; i < want.size(); ++i)
      if (!matches(want[i], got[i], path + "[" + std::to_string(i) + "]", why)) return false;
    return true;
  }
  if (want.is_number() && got.is_number()) {
    return want.get<double>() == got.get<double>() || differ("another value");
  }
  return want == got || differ("another value");
}

fl::Key key() {
  fl::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(7 * i + 3);
  return k;
}

// `fms serve` without --mission: one idle uav1 at the origin, the real host, the link server.
struct Served {
  Served() {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec)).value();
    fms::console::ServiceOptions so;
    so.speed = 5;
    service = std::make_unique<fms::console::HostService>(host, so);
    fl::ServerOptions o;
    o.key = key();
    o.command_silence_s = 10;  // the machine may be loaded; the client pings every second
    server = std::make_unique<fl::Server>(*service, o);
  }
  ~Served() {
    server.reset();
    service.reset();
  }
  fl::ClientOptions client(bool command) const {
    fl::ClientOptions c;
    c.port = server->port();
    c.key = key();
    c.command = command;
    return c;
  }
  fms::host::VehicleHost host;
  std::unique_ptr<fms::console::HostService> service;
  std::unique_ptr<fl::Server> server;
};

}  // namespace

TEST(LinkDoc, TheMatcherSeesADifference) {
  std::string why;
  const json want = json::parse(R"({"ok":true,"n":2,"t":"<number>","text":"at <number> s"})");
  EXPECT_TRUE(matches(want, json::parse(R"({"ok":true,"n":2,"t":1.5,"text":"at 1.5 s"})"), "", why))
      << why;
  EXPECT_FALSE(
      matches(want, json::parse(R"({"ok":true,"n":3,"t":1.5,"text":"at 1.5 s"})"), "", why));
  EXPECT_NE(why.find(".n: another value"), std::string::npos) << why;
  EXPECT_FALSE(
      matches(want, json::parse(R"({"ok":true,"n":2,"t":"1","text":"at 1.5 s"})"), "", why));
  EXPECT_FALSE(matches(want, json::parse(R"({"ok":true,"n":2,"t":1,"text":"at x s"})"), "", why));
  EXPECT_FALSE(
      matches(want, json::parse(R"({"ok":true,"n":2,"t":1,"text":"at 1 s","x":0})"), "", why));
  EXPECT_NE(why.find("'x' is not documented"), std::string::npos) << why;
  EXPECT_FALSE(matches(want, json::parse(R"({"ok":true,"t":1,"text":"at 1 s"})"), "", why));
  EXPECT_TRUE(string_matches("a (b) <text>.", "a (b) anything at all."));
  EXPECT_FALSE(string_matches("a (b) <text>.", "a (b) anything at all"));
}

TEST(LinkDoc, EveryOpHasAnExample) {
  std::string error;
  const std::vector<Example> list = examples(marked_blocks(read_doc()), error);
  ASSERT_TRUE(error.empty()) << error;
  std::set<std::string> documented;
  for (const Example& e : list) documented.insert(json::parse(e.request.text).value("op", ""));
  std::vector<std::string> ops = fms::console::HostService::ops();
  ops.insert(ops.end(), kLinkOps.begin(), kLinkOps.end());
  for (const std::string& op : ops)
    EXPECT_TRUE(documented.contains(op))
        << "docs/link.md has no example of '" << op
        << "' (a ```json link-request block and its ```json link-reply)";
  // And every op documented exists, but the example of an unknown one.
  for (const Example& e : list) {
    const std::string op = json::parse(e.request.text).value("op", "");
    const json reply = json::parse(e.reply.text);
    if (reply.value("error", std::string()).starts_with("unknown command")) continue;
    EXPECT_TRUE(std::find(ops.begin(), ops.end(), op) != ops.end())
        << "docs/link.md:" << e.request.line << ": '" << op << "' is not an op of the link";
  }
}

TEST(LinkDoc, TheExamplesGetTheDocumentedReplies) {
  const std::vector<Block> blocks = marked_blocks(read_doc());
  std::string error;
  const std::vector<Example> list = examples(blocks, error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_GE(list.size(), 26u);

  Served w;
  std::mutex mutex;
  std::vector<json> telemetry;
  fl::Client commander(w.client(true));
  ASSERT_TRUE(commander.commander());
  fl::ClientOptions watcher_options = w.client(false);
  watcher_options.on_telemetry = [&](const json& j) {
    std::lock_guard lock(mutex);
    telemetry.push_back(j);
  };
  fl::Client watcher(watcher_options);

  for (const Example& e : list) {
    const json request = json::parse(e.request.text);
    const json want = json::parse(e.reply.text);
    ASSERT_TRUE(e.request.via == "command" || e.request.via == "telemetry")
        << "docs/link.md:" << e.request.line << ": unknown link '" << e.request.via << "'";
    fl::Client& link = e.request.via == "telemetry" ? watcher : commander;
    json got = link.call(request, fms::console::reply_timeout_s(request.value("op", "")));
    EXPECT_TRUE(got.contains("re")) << got.dump();
    got.erase("re");  // the counter of the request: every reply has it, the examples leave it out
    std::string why;
    EXPECT_TRUE(matches(want, got, "", why))
        << "docs/link.md:" << e.reply.line << ": the reply to " << request.dump()
        << " differs: " << why << "\n  the reply: " << got.dump();
  }

  // The telemetry the doc shows was received (the watcher's link, the whole session long).
  std::lock_guard lock(mutex);
  for (const Block& b : blocks) {
    if (b.kind != "telemetry") continue;
    const json want = json::parse(b.text);
    std::string why, last;
    bool seen = false;
    for (const json& got : telemetry) {
      if (got.value("kind", "") != want.value("kind", "")) continue;
      if (matches(want, got, "", why)) {
        seen = true;
        break;
      }
      last = why;
    }
    EXPECT_TRUE(seen) << "docs/link.md:" << b.line << ": no telemetry message like it came ("
                      << telemetry.size() << " came; the last of its kind differs: " << last << ")";
  }
}
