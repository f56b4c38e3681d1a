// The console's command table (runtime/console/commands.h) walked whole: every command has its
// help and is completed, every request is sent by its command's parser and answered by the
// service's dispatch (not "unknown command"), the authority and the time-outs are the table's,
// and a command missing from the table is refused everywhere: parsing, help, completion, the
// service, the link's authority check.
#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "compiler/compiler.h"
#include "console/commands.h"
#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "peg/flight.h"

using nlohmann::json;
namespace console = fms::console;

namespace {

bool contains(const std::vector<std::string>& words, const std::string& w) {
  return std::find(words.begin(), words.end(), w) != words.end();
}

// Answers every request ok and remembers it; one vehicle, uav1.
class RecordingBackend : public console::Backend {
 public:
  json call(const json& request) override {
    requests.push_back(request);
    if (request.value("op", "") == "vehicles")
      return {{"ok", true}, {"vehicles", {{{"name", "uav1"}}}}, {"text", "uav1"}};
    return {{"ok", true}, {"text", "ok"}};
  }
  void set_telemetry(std::function<void(const json&)>) override {}
  std::string where() const override { return "test"; }
  void close() override {}
  std::vector<json> requests;
};

std::vector<std::string> words_of(const std::string& line) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while ((at = line.find_first_not_of(' ', at)) != std::string::npos) {
    const std::size_t end = line.find(' ', at);
    out.push_back(line.substr(at, end - at));
    at = end;
  }
  return out;
}

console::ParsedLine parse(const std::string& line, const std::string& vehicle = "uav1") {
  const std::vector<std::string> w = words_of(line);
  const std::size_t after = line.find(w[0]) + w[0].size();
  std::string rest = line.substr(after);
  rest.erase(0, rest.find_first_not_of(' '));
  return console::parse_line(w, rest, vehicle);
}

// A file the parsers can read.
struct TempFile {
  explicit TempFile(const std::string& text) { std::ofstream(path) << text; }
  ~TempFile() { std::filesystem::remove(path); }
  std::string path = std::filesystem::temp_directory_path() / "fms_commands_test.txt";
};

// A line that sends each request, and the fields that make the service refuse it harmlessly
// (on a vehicle standing on the ground, nothing flown).
struct Sample {
  std::string line;
  json harmless;
};
std::map<std::string, Sample> samples(const std::string& file) {
  return {
      {"vehicles", {"vehicles", {}}},
      {"spawn", {"spawn uav2 at 10,0", {{"name", "9"}}}},
      {"status", {"status", {}}},
      {"home", {"home", {}}},
      {"rtl", {"rtl", {}}},
      {"load", {"load " + file, {{"file", "x.vcl"}, {"vcl", ""}}}},
      {"run", {"run", {}}},
      {"pause", {"pause", {}}},
      {"resume", {"resume", {}}},
      {"abort", {"abort", {}}},
      {"land", {"land", {}}},
      {"vcl", {"vcl Hover (0, 0, -3) abs 2 sec", {{"text", ";"}}}},
      {"insert", {"insert Land", {{"text", ";"}}}},
      {"replace", {"replace Land", {{"text", ";"}}}},
      {"wait", {"wait done", {{"until", "later"}}}},
      {"policy", {"policy show", {{"action", "frob"}}}},
      {"reward", {"reward " + file, {{"text", "not lua ("}}}},
      {"prior", {"prior " + file, {{"text", "not lua ("}}}},
      {"peg_start", {"peg start --seed 3", {{"args", {"--frob"}}}}},
      {"peg_status", {"peg status", {}}},
      {"peg_wait", {"peg wait", {}}},
      {"peg_stop", {"peg stop", {}}},
      {"take", {"take", {}}},
      {"release", {"release", {}}},
  };
}

// A console on a RecordingBackend whose output is kept: printed() is all of it so far.
struct PrintingConsole {
  RecordingBackend backend;
  std::FILE* out = std::tmpfile();
  console::Console con{backend, [this] {
                         console::ConsoleOptions o;
                         o.out = out;
                         return o;
                       }()};
  ~PrintingConsole() { std::fclose(out); }
  std::string printed() {
    std::fflush(out);
    std::rewind(out);
    std::string text;
    for (int ch; (ch = std::fgetc(out)) != EOF;) text += static_cast<char>(ch);
    return text;
  }
};

}  // namespace

TEST(ConsoleCommandTable, EveryCommandHasItsHelpAndIsCompleted) {
  PrintingConsole pc;
  console::Console& con = pc.con;
  const std::vector<std::string> first = console::complete("").words;
  const std::vector<std::string> after_help = console::complete("help ").words;
  ASSERT_FALSE(console::command_table().empty());
  for (const console::CommandInfo& c : console::command_table()) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(std::string(c.usage).starts_with(c.name)) << c.usage;
    EXPECT_GT(std::string(c.help).size(), 10u);
    EXPECT_TRUE(contains(first, c.name));
    EXPECT_TRUE(contains(after_help, c.name));
    EXPECT_EQ(console::find_command(c.name), &c);
    EXPECT_EQ(&console::info(c.command), &c);
    EXPECT_TRUE(con.execute(std::string("help ") + c.name));
  }
  // `help` lists them all, in the table's order.
  EXPECT_TRUE(con.execute("help"));
  const std::string printed = pc.printed();
  std::string names;
  for (const console::CommandInfo& c : console::command_table())
    names += (names.empty() ? "" : " ") + std::string(c.name);
  EXPECT_NE(printed.find("commands: " + names + " ('help COMMAND' for one)\n"), std::string::npos)
      << printed;
  for (const console::CommandInfo& c : console::command_table())
    EXPECT_NE(printed.find(console::help_text(c) + "\n"), std::string::npos) << c.name;
}

// `help peg` lists every flag `peg start` takes, as the flags' one declaration has them (the
// name, the value, the default), and none it does not take. The help used to list ten of the
// twenty by hand and defer the rest to 'fms peg fly --help'; a flag added to
// peg::add_flight_flags without reaching the help fails here.
TEST(ConsoleCommandTable, HelpPegListsEveryFlagOfPegStartFromItsDeclaration) {
  PrintingConsole pc;
  ASSERT_TRUE(pc.con.execute("help peg"));
  const std::string printed = pc.printed();
  CLI::App app;
  fms::peg::FlightFlags flags;
  fms::peg::add_flight_flags(app, flags, false);
  std::size_t declared = 0;
  for (const CLI::Option* opt : app.get_options()) {
    if (opt == app.get_help_ptr()) continue;
    ASSERT_FALSE(opt->get_lnames().empty()) << opt->get_name();
    std::string listed = "--" + opt->get_lnames().front();
    if (!opt->get_type_name().empty()) listed += " " + opt->get_type_name();
    if (!opt->get_default_str().empty()) listed += " (" + opt->get_default_str() + ")";
    EXPECT_NE(printed.find(" " + listed), std::string::npos) << listed << " not in: " << printed;
    ++declared;
  }
  EXPECT_GE(declared, 20u);
  // A value check, not a name check only: the defaults are the flown game's.
  EXPECT_NE(printed.find("--cell M (10)"), std::string::npos) << printed;
  EXPECT_NE(printed.find("--pursuers K (2)"), std::string::npos) << printed;
  // The CLI's own output flags are not peg start's.
  EXPECT_EQ(printed.find("--svg"), std::string::npos) << printed;
  EXPECT_EQ(printed.find("--json"), std::string::npos) << printed;
}

TEST(ConsoleCommandTable, EveryRequestIsSentByItsCommandAndNoCommandIsWithoutOne) {
  const TempFile file("TakeoffTo (0, 0, -3) abs\nLand\n");
  const std::map<std::string, Sample> lines = samples(file.path);
  for (const console::RequestInfo& r : console::request_table()) {
    SCOPED_TRACE(r.op);
    const console::CommandInfo& c = console::info(r.command);
    EXPECT_NE(c.door, console::Door::kConsole) << "the console's own commands send nothing";
    EXPECT_EQ(console::find_request(r.op), &r);
    EXPECT_EQ(&console::info(r.request), &r);
    const auto it = lines.find(r.op);
    ASSERT_NE(it, lines.end()) << "this test has no line that sends '" << r.op << "'";
    ASSERT_TRUE(it->second.line.starts_with(c.name));
    const console::ParsedLine p = parse(it->second.line);
    EXPECT_EQ(p.error, "");
    EXPECT_EQ(p.command, &c);
    EXPECT_EQ(p.request.value("op", ""), r.op) << p.request.dump();
    EXPECT_EQ(p.request.contains("vehicle"), r.target == console::Target::kVehicle);
    EXPECT_EQ(console::needs_authority(r.op), r.authority == console::Authority::kCommander);
    EXPECT_EQ(console::reply_timeout_s(r.op), r.lasts == console::Lasts::kUntilDone ? 86400 : 60);
    if (r.target == console::Target::kVehicle) {
      EXPECT_EQ(parse(it->second.line, "").error, "no vehicle selected ('spawn NAME' adds one)");
    }
  }
  for (const console::CommandInfo& c : console::command_table()) {
    const bool sends =
        std::any_of(console::request_table().begin(), console::request_table().end(),
                    [&](const console::RequestInfo& r) { return r.command == c.command; });
    EXPECT_EQ(sends, c.door != console::Door::kConsole) << c.name;
    // A command the console answers itself is parsed, and sends nothing.
    if (c.door == console::Door::kConsole) {
      const console::ParsedLine p = parse(std::string(c.name) + " x y z");
      EXPECT_EQ(p.error, std::string("usage: ") + c.usage) << c.name;
      EXPECT_TRUE(p.request.is_null());
    }
  }
}

TEST(ConsoleCommandTable, TheServiceAnswersEveryRequestOfTheTableWithItsAuthority) {
  fms::host::VehicleHost host;
  fms::host::VehicleSpec spec;
  spec.name = "uav1";
  host.add_vehicle(std::move(spec)).value();
  console::ServiceOptions so;
  so.speed = 0;
  console::HostService service(host, so);
  for (const console::RequestInfo& r : console::request_table()) {
    SCOPED_TRACE(r.op);
    json request = samples("x").at(r.op).harmless;
    request["op"] = r.op;
    if (r.target == console::Target::kVehicle) request["vehicle"] = "uav1";
    const json reply = service.call(request);
    EXPECT_TRUE(reply.contains("ok")) << reply.dump();
    const std::string error = reply.value("error", std::string());
    EXPECT_FALSE(error.starts_with("unknown command")) << reply.dump();
    EXPECT_FALSE(error.starts_with("internal error")) << reply.dump();
    EXPECT_EQ(service.needs_authority(r.op), r.authority == console::Authority::kCommander);
    if (r.target == console::Target::kVehicle) {
      request.erase("vehicle");
      EXPECT_EQ(service.call(request).value("error", ""), "no vehicle given");
    }
  }
  // The ops the service lists are the table's service requests, in its order.
  std::vector<std::string> want;
  for (const console::RequestInfo& r : console::request_table())
    if (console::info(r.command).door == console::Door::kService) want.emplace_back(r.op);
  EXPECT_EQ(console::HostService::ops(), want);
}

TEST(ConsoleCommandTable, ACommandMissingFromTheTableIsRefusedEverywhere) {
  const console::ParsedLine p = parse("frobnicate now");
  EXPECT_EQ(p.command, nullptr);
  EXPECT_EQ(p.error, "unknown command 'frobnicate' (help lists the commands)");
  EXPECT_TRUE(p.request.is_null());
  EXPECT_EQ(console::find_command("frobnicate"), nullptr);
  EXPECT_EQ(console::find_request("frobnicate"), nullptr);
  EXPECT_FALSE(contains(console::complete("").words, "frobnicate"));
  EXPECT_TRUE(console::complete("frobnicate ").words.empty());
  EXPECT_FALSE(console::complete("frobnicate ").files);
  EXPECT_TRUE(console::needs_authority("frobnicate"));
  EXPECT_EQ(console::reply_timeout_s("frobnicate"), 60);
  // The console's own commands are no requests: the service does not take them either.
  fms::host::VehicleHost host;
  fms::host::VehicleSpec spec;
  spec.name = "uav1";
  host.add_vehicle(std::move(spec)).value();
  console::HostService service(host, {});
  for (const char* op : {"frobnicate", "help", "use", "watch", "log", "quit", "peg", "ping"}) {
    EXPECT_EQ(service.call({{"op", op}, {"vehicle", "uav1"}}).value("error", ""),
              std::string("unknown command '") + op + "'");
    EXPECT_TRUE(service.needs_authority(op)) << op;
  }
  RecordingBackend backend;
  console::ConsoleOptions o;
  o.out = std::tmpfile();
  console::Console con(backend, o);
  backend.requests.clear();
  EXPECT_FALSE(con.execute("frobnicate now"));
  EXPECT_FALSE(con.execute("help frobnicate"));
  EXPECT_TRUE(backend.requests.empty());
  std::fclose(o.out);
}

TEST(ConsoleCommandTable, CompletionFollowsTheTable) {
  EXPECT_TRUE(console::complete("load ").files);
  EXPECT_TRUE(console::complete("reward ").files);
  EXPECT_TRUE(console::complete("log ").files);
  EXPECT_EQ(console::complete("policy ").words,
            (std::vector<std::string>{"load", "swap", "rollback", "show"}));
  EXPECT_TRUE(console::complete("policy swap ").files);
  EXPECT_EQ(console::complete("wait ").words, std::vector<std::string>{"done"});
  EXPECT_EQ(console::complete("vcl FlyTo (1, 2, 3) ").words, console::vcl_keywords());
  EXPECT_TRUE(console::complete("status ").words.empty());
  EXPECT_FALSE(console::complete("status ").files);
}

// The words completed after vcl, insert and replace are the compiler's keywords, every one of
// them (21 of its 29 were before: no rad, ft, knots, mph, m, fps, kmps, kmph).
TEST(ConsoleCommandTable, CompletionOffersEveryCompilerKeyword) {
  const std::vector<std::string> keywords = fms::compiler::keywords();
  EXPECT_GE(keywords.size(), 29u);
  for (const char* command : {"vcl ", "insert Hover (0, 0, -3) ", "replace "}) {
    const std::vector<std::string> offered = console::complete(command).words;
    for (const std::string& k : keywords) EXPECT_TRUE(contains(offered, k)) << command << k;
    EXPECT_EQ(offered.size(), keywords.size()) << command;
  }
  for (const char* k : {"TakeoffTo", "heading", "rad", "ft", "knots", "mph", "kmph", "repeat"})
    EXPECT_TRUE(contains(keywords, k)) << k;
}
