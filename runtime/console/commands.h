// The one table of the console's commands. Everything about a command comes from here: its
// name, its arguments (usage) and help, who answers it, what its arguments complete to, the
// requests it sends, which vehicle each acts on, whether it needs command authority and how long
// it may take to answer. The console's help, parsing and completion, the command service's
// dispatch (one handler per request), the link's authority check and the console's reply
// time-outs all read it, as will every door that takes the console's commands (the web
// station, MAVLink). Adding a command is one line here, one parser and, for a request, one
// handler: a missing parser or handler does not build.
//
// FMS_CONSOLE_COMMANDS(C): C(name, door, "completes", "usage", "help"), in the order `help`
// lists them.
//   door       who answers it: kConsole (the console itself, nothing is sent), kLink (the
//              link's command authority; in-process there is none to take), kService (the
//              command service on the vehicle host, in-process or behind `fms serve`)
//   completes  what each argument completes to, by position, the last repeating: a word list
//              "a|b", FILE (file names), VCL (the compiler's keywords), COMMAND (these names);
//              "" nothing
//
// FMS_CONSOLE_REQUESTS(R): R(op, command, target, authority, lasts), every request a command
// sends, in the order docs/link.md documents them.
//   command    the command (above) that sends it
//   target     kVehicle: it acts on the vehicle its "vehicle" names (the console's selected
//              one); kWorld: on none in particular
//   authority  kCommander: only the commanding console may send it; kAnyone: any console
//   lasts      kAtOnce: answered at once (a console over the link gives up after 60 s);
//              kUntilDone: when what it waits for has happened (the service bounds it in the
//              host's time)
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "result/result.h"

namespace fms::console {

// clang-format off
#define FMS_CONSOLE_COMMANDS(C)                                                                 \
  C(help,     kConsole, "COMMAND", "help [COMMAND]", "list the commands, or describe one")        \
  C(vehicles, kService, "", "vehicles", "list the vehicles, their state and mode")                \
  C(spawn,    kService, "", "spawn NAME [at N,E]",                                               \
    "add a vehicle standing on the ground at N,E (m)")                                           \
  C(use,      kConsole, "", "use NAME", "select the vehicle the commands below act on")           \
  C(load,     kService, "FILE", "load FILE",                                                     \
    "load a mission (.vcl, .vclb, .plan, .waypoints) for the selected vehicle, checked as "      \
    "'fms fly' checks it, against the vehicle's state now; it flies on 'run'. If it fails, the " \
    "mission loaded before stays")                                                               \
  C(run,      kService, "", "run",                                                               \
    "fly the loaded mission (replaces whatever the vehicle was flying)")                         \
  C(pause,    kService, "", "pause", "hold in place; 'resume' continues the mode in progress")    \
  C(resume,   kService, "", "resume", "continue after 'pause'")                                  \
  C(abort,    kService, "", "abort", "drop the rest of the mission and hover in place")          \
  C(land,     kService, "", "land", "drop the rest of the mission and land where the vehicle is") \
  C(rtl,      kService, "", "rtl",                                                               \
    "return to launch: replace the rest of the mission with a stop-over FlyTo home at cruise "   \
    "speed and the present altitude, then Land")                                                 \
  C(home,     kService, "", "home",                                                              \
    "where the selected vehicle's rtl flies: where it last took off (or was spawned)")           \
  C(vcl,      kService, "VCL", "vcl TEXT",                                                       \
    "append dynamic VCL (';' separates commands), compiled against the vehicle's state now")    \
  C(insert,   kService, "VCL", "insert TEXT",                                                    \
    "dynamic VCL to fly right after the mode in progress")                                       \
  C(replace,  kService, "VCL", "replace TEXT",                                                   \
    "dynamic VCL that replaces the rest of the mission at once")                                 \
  C(status,   kService, "", "status",                                                            \
    "the selected vehicle: state, mode, mission line, position")                                 \
  C(wait,     kService, "done", "wait done|SECONDS",                                             \
    "wait until the selected vehicle has finished its mission (or for SECONDS of simulated "     \
    "time, at most 86400); Ctrl-C stops waiting")                                                \
  C(watch,    kConsole, "", "watch [SECONDS]",                                                   \
    "live telemetry until Enter or Ctrl-C (or for SECONDS)")                                     \
  C(policy,   kService, "load|swap|rollback|show FILE",                                          \
    "policy load FILE | swap FILE | rollback | show",                                            \
    "the selected vehicle's strategy policy (Lua, docs/lua-api.md): a swap is validated "        \
    "first; on failure the running one stays")                                                   \
  C(reward,   kService, "FILE", "reward FILE",                                                   \
    "the selected vehicle's reward script (operator objectives)")                                \
  C(prior,    kService, "FILE", "prior FILE",                                                    \
    "the selected vehicle's prior script (a priori knowledge)")                                  \
  C(peg,      kService, "", "peg start [FLAGS] | status | wait | stop",                          \
    "the pursuit-evasion game flown (docs/peg.md): the first vehicles are the pursuers (missing " \
    "ones are spawned), each decision a FlyTo through the envelope gate; 'wait' until it is "    \
    "over, 'stop' holds them. FLAGS, those of 'fms peg fly' (its --help describes them), "       \
    "with their defaults:") /* then peg_start_flags(), as help_text() adds them */               \
  C(log,      kConsole, "FILE", "log FILE | log off", "append every event to FILE as JSON lines") \
  C(take,     kLink, "", "take", "take command authority (over the link)")                        \
  C(release,  kLink, "", "release", "give command authority up (over the link)")                  \
  C(quit,     kConsole, "", "quit [--force]",                                                    \
    "leave the console (a commanding console releases command first); with vehicles in the "    \
    "air it asks first, and a script needs --force")

#define FMS_CONSOLE_REQUESTS(R)                                  \
  R(vehicles,   vehicles, kWorld,   kAnyone,    kAtOnce)         \
  R(spawn,      spawn,    kWorld,   kCommander, kAtOnce)         \
  R(status,     status,   kVehicle, kAnyone,    kAtOnce)         \
  R(home,       home,     kVehicle, kAnyone,    kAtOnce)         \
  R(rtl,        rtl,      kVehicle, kCommander, kAtOnce)         \
  R(load,       load,     kVehicle, kCommander, kAtOnce)         \
  R(run,        run,      kVehicle, kCommander, kAtOnce)         \
  R(pause,      pause,    kVehicle, kCommander, kAtOnce)         \
  R(resume,     resume,   kVehicle, kCommander, kAtOnce)         \
  R(abort,      abort,    kVehicle, kCommander, kAtOnce)         \
  R(land,       land,     kVehicle, kCommander, kAtOnce)         \
  R(vcl,        vcl,      kVehicle, kCommander, kAtOnce)         \
  R(insert,     insert,   kVehicle, kCommander, kAtOnce)         \
  R(replace,    replace,  kVehicle, kCommander, kAtOnce)         \
  R(wait,       wait,     kVehicle, kAnyone,    kUntilDone)      \
  R(policy,     policy,   kVehicle, kCommander, kAtOnce)         \
  R(reward,     reward,   kVehicle, kCommander, kAtOnce)         \
  R(prior,      prior,    kVehicle, kCommander, kAtOnce)         \
  R(peg_start,  peg,      kWorld,   kCommander, kAtOnce)         \
  R(peg_status, peg,      kWorld,   kAnyone,    kAtOnce)         \
  R(peg_wait,   peg,      kWorld,   kAnyone,    kUntilDone)      \
  R(peg_stop,   peg,      kWorld,   kCommander, kAtOnce)         \
  R(take,       take,     kWorld,   kAnyone,    kAtOnce)         \
  R(release,    release,  kWorld,   kAnyone,    kAtOnce)
// clang-format on

enum class Door : std::uint8_t { kConsole, kLink, kService };
enum class Target : std::uint8_t { kWorld, kVehicle };
enum class Authority : std::uint8_t { kAnyone, kCommander };
enum class Lasts : std::uint8_t { kAtOnce, kUntilDone };

// Every command by its name (Command::load, ...), in the table's order.
enum class Command : std::uint8_t {
#define FMS_COMMAND_ENUM(name, ...) name,
  FMS_CONSOLE_COMMANDS(FMS_COMMAND_ENUM)
#undef FMS_COMMAND_ENUM
};
// Every request by its op (Request::peg_start, ...), in the table's order.
enum class Request : std::uint8_t {
#define FMS_REQUEST_ENUM(op, ...) op,
  FMS_CONSOLE_REQUESTS(FMS_REQUEST_ENUM)
#undef FMS_REQUEST_ENUM
};

struct CommandInfo {
  const char* name;
  const char* usage;
  const char* help;
  Command command;
  Door door;
  const char* completes;
};

struct RequestInfo {
  const char* op;
  Request request;
  Command command;  // the command that sends it
  Target target;
  Authority authority;
  Lasts lasts;
};

// Every console command, in the order `help` lists them.
const std::vector<CommandInfo>& command_table();
// Every request, in the order docs/link.md documents them.
const std::vector<RequestInfo>& request_table();
const CommandInfo& info(Command command);
const RequestInfo& info(Request request);
// The command of this name (or an alias of it: `exit` is `quit`), or null.
const CommandInfo* find_command(std::string_view name);
// The request of this op, or null.
const RequestInfo* find_request(std::string_view op);
// Whether a console without command authority is refused `op`; an op not in the table is.
bool needs_authority(std::string_view op);
// How long a console over the link waits for the reply to request `op`, in wall seconds: a wait
// (`wait`, `peg_wait`) lasts as long as the mission or game it waits for, and the server bounds
// it in the host's time; any other request is answered at once or fails after 60 s.
double reply_timeout_s(std::string_view op);

// What `help NAME` prints of a command: "USAGE: HELP"; for `peg`, followed by the flags of
// `peg start` (peg_start_flags), so that the help cannot leave out a flag or miss a default.
std::string help_text(const CommandInfo& command);
// The flags `peg start` takes, from their one declaration (peg::add_flight_flags, which
// `fms peg fly` and the service's parser read): "--grid N (10) --cell M (10) ... --seed S (1)",
// each as NAME VALUE (DEFAULT), in the order they are declared.
std::string peg_start_flags();

// " (did you mean 'status'?)" for a near miss of a command's name (one edit for short names,
// two from five letters, or the one command the word begins), else empty.
std::string did_you_mean(const std::string& word);

// The VCL words completed after vcl/insert/replace: the compiler's keywords (compiler::keywords).
const std::vector<std::string>& vcl_keywords();

// What the word being completed may become, `before` being the line up to it: words to choose
// from, or file names.
struct Completion {
  std::vector<std::string> words;
  bool files = false;
};
Completion complete(std::string_view before);

// One line of console commands as the request it sends: `request` ({"op": ...}, "vehicle" set
// to `vehicle` for a request that targets one), or `error` (the line's refusal: its usage, a
// file that cannot be read, an unknown command, no vehicle selected). A command the console
// answers itself (help, use, watch, log, quit) gives neither: `command` says which it is.
// The files a command names (load, policy, reward, prior, peg start's) are read here, where the
// operator is; the service opens no path.
struct ParsedLine {
  const CommandInfo* command = nullptr;  // null for an unknown command
  nlohmann::json request;                // null unless the line is a request
  std::string error;
};
ParsedLine parse_line(const std::vector<std::string>& words, const std::string& rest,
                      const std::string& vehicle);
// A line as typed, split as parse_line takes it: its words (at white space) and the rest of the
// line after the first word, both trimmed.
struct LineWords {
  std::vector<std::string> words;
  std::string rest;
};
LineWords split_line(const std::string& line);
// Where the parsers read the files a line names: the console reads the operator's own
// (io::read_file); a door whose operator is elsewhere (the web station) gives a reader that
// hands over the bytes the operator sent, or refuses, so the host opens no path a line names.
using FileReader = std::function<Result<std::string>(const std::string& path)>;
ParsedLine parse_line(const std::vector<std::string>& words, const std::string& rest,
                      const std::string& vehicle, const FileReader& read_file);

}  // namespace fms::console
