// The web station (runtime/station, docs/station.md) over loopback with a raw HTTP/WebSocket
// client (ws_client.h): the log-in and its refusals, the WebSocket's session and Origin checks,
// lines through the console's parser to the real command service, command authority shared
// with a console on the link, status and events, dropped files through the one loader, and
// malformed messages.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "console/commands.h"
#include "console/service.h"
#include "host/host.h"
#include "link/client.h"
#include "link/server.h"
#include "station/station.h"
#include "station/ws_client.h"

namespace {

using fms::station::test::cookie_of;
using fms::station::test::http_get;
using fms::station::test::http_request;
using fms::station::test::WsClient;
using nlohmann::json;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

struct StationWorld : ::testing::Test {
  void SetUp() override { start(); }
  void start(fms::station::StationOptions options = {}) {
    for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(i * 7 + 3);
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    static_cast<void>(host.add_vehicle(std::move(spec)));  // one vehicle, a good name
    fms::console::ServiceOptions service_options;
    service_options.speed = speed;
    service = std::make_unique<fms::console::HostService>(host, service_options);
    fms::link::ServerOptions so;
    so.key = key;
    server = std::make_unique<fms::link::Server>(*service, so);
    options.key = key;
    options.game = [this] { return service->game_view(); };
    options.log = [this](const std::string& line) {
      std::lock_guard lock(log_mutex);
      log += line + "\n";
    };
    station = std::make_unique<fms::station::Station>(*service, *server, options);
    port = station->port();
  }
  void TearDown() override {
    station.reset();
    server.reset();
    service.reset();
  }
  std::string login() {
    const auto a = http_get(port, "/?token=" + fms::station::login_token(key));
    EXPECT_EQ(a.status, 303);
    return cookie_of(a);
  }
  std::string origin() const { return "http://127.0.0.1:" + std::to_string(port); }
  // A logged-in page's WebSocket, its hello read.
  std::unique_ptr<WsClient> page(json* hello = nullptr) {
    auto ws = std::make_unique<WsClient>(port, login(), origin());
    EXPECT_EQ(ws->status(), 101) << ws->answer().body;
    const json h = ws->next_of_type("hello");
    EXPECT_FALSE(h.is_null());
    if (hello) *hello = h;
    return ws;
  }
  std::unique_ptr<fms::link::Client> console(bool command) {
    fms::link::ClientOptions co;
    co.port = server->port();
    co.key = key;
    co.command = command;
    co.on_telemetry = [this](const json& t) {
      std::lock_guard lock(log_mutex);
      console_telemetry.push_back(t);
    };
    return std::make_unique<fms::link::Client>(co);
  }
  bool console_saw(const std::function<bool(const json&)>& want, double timeout_s = 5) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard lock(log_mutex);
        for (const json& t : console_telemetry)
          if (want(t)) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  double speed = 1;  // the world flies at real time x speed (0: as fast as it computes)
  fms::link::Key key{};
  fms::host::VehicleHost host;
  std::unique_ptr<fms::console::HostService> service;
  std::unique_ptr<fms::link::Server> server;
  std::unique_ptr<fms::station::Station> station;
  std::uint16_t port = 0;
  std::mutex log_mutex;
  std::string log;
  std::vector<json> console_telemetry;
};

using StationLogin = StationWorld;
using StationSession = StationWorld;

TEST(StationAddress, ParsesAddrPortAndPortAloneAndNamesWhatIsWrong) {
  const auto a = fms::station::parse_http_address("127.0.0.1:8080");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->bind, "127.0.0.1");
  EXPECT_EQ(a->port, 8080);
  const auto p = fms::station::parse_http_address("0");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->bind, "127.0.0.1");
  EXPECT_EQ(p->port, 0);
  EXPECT_EQ(fms::station::parse_http_address("localhost:80").error().text(),
            "'localhost:80': the address must be an IPv4 address such as 127.0.0.1, not "
            "'localhost' (ADDR:PORT)");
  EXPECT_EQ(fms::station::parse_http_address("127.0.0.1:70000").error().text(),
            "'127.0.0.1:70000': the port must be a number from 0 to 65535, not '70000' "
            "(ADDR:PORT)");
}

TEST_F(StationLogin, TheUrlCarriesTheTokenDerivedFromTheLinkKey) {
  const std::string token = fms::station::login_token(key);
  EXPECT_TRUE(std::regex_match(token, std::regex("[0-9a-f]{64}"))) << token;
  EXPECT_EQ(station->login_url(), "http://127.0.0.1:" + std::to_string(port) + "/?token=" + token);
  fms::link::Key other = key;
  other[0] ^= 1;
  EXPECT_NE(fms::station::login_token(other), token);
}

TEST_F(StationLogin, AWrongTokenIsRefused403WithNoCookie) {
  std::string wrong = fms::station::login_token(key);
  wrong[0] = wrong[0] == '0' ? '1' : '0';
  for (const std::string& t : {wrong, std::string("abc"), std::string(300, 'a'), std::string()}) {
    const auto a = http_get(port, "/?token=" + t);
    EXPECT_EQ(a.status, 403) << t;
    EXPECT_TRUE(contains(a.body, "wrong log-in token")) << a.body;
    EXPECT_EQ(a.header("set-cookie"), "");
  }
  EXPECT_EQ(station->stats().refused_token, 4u);
}

TEST_F(StationLogin, WithoutACookieEveryPathIs401) {
  for (const std::string path : {"/", "/index.html", "/station.js", "/station.css", "/nope"}) {
    const auto a = http_get(port, path);
    EXPECT_EQ(a.status, 401) << path;
    EXPECT_TRUE(contains(a.body, "log in with the URL fms serve printed")) << a.body;
  }
  // A cookie the server never gave is no log-in.
  const auto forged =
      http_get(port, "/", "Cookie: fms_session=00112233445566778899aabbccddeeff\r\n");
  EXPECT_EQ(forged.status, 401);
}

TEST_F(StationLogin, TheRightTokenGivesAnHttpOnlyStrictCookieAndThePage) {
  const auto a = http_get(port, "/?token=" + fms::station::login_token(key));
  ASSERT_EQ(a.status, 303);
  EXPECT_EQ(a.header("location"), "/");
  const std::string set = a.header("set-cookie");
  EXPECT_TRUE(std::regex_match(
      set, std::regex("fms_session=[0-9a-f]{32}; HttpOnly; SameSite=Strict; Path=/")))
      << set;
  const std::string cookie = cookie_of(a);
  const auto page = http_get(port, "/", "Cookie: " + cookie + "\r\n");
  ASSERT_EQ(page.status, 200);
  EXPECT_EQ(page.header("content-type"), "text/html; charset=utf-8");
  EXPECT_TRUE(contains(page.header("content-security-policy"), "default-src 'self'"));
  EXPECT_EQ(page.header("x-frame-options"), "DENY");
  // The page is the file of runtime/station/web/, built into the binary.
  std::ifstream in(std::string(FMS_SOURCE_DIR) + "/runtime/station/web/index.html",
                   std::ios::binary);
  std::stringstream file;
  file << in.rdbuf();
  EXPECT_EQ(page.body, file.str());
  EXPECT_EQ(http_get(port, "/nope", "Cookie: " + cookie + "\r\n").status, 404);
  EXPECT_EQ(http_request(port, "POST", "/", "Cookie: " + cookie + "\r\n").status, 405);
  // Two log-ins, two sessions: the first cookie stays good.
  EXPECT_NE(login(), cookie);
  EXPECT_EQ(http_get(port, "/", "Cookie: " + cookie + "\r\n").status, 200);
}

TEST_F(StationLogin, TheWebSocketChecksTheSessionAndTheOrigin) {
  const std::string cookie = login();
  {
    WsClient none(port, "", origin());
    EXPECT_EQ(none.status(), 401);
  }
  {
    WsClient forged(port, "fms_session=00112233445566778899aabbccddeeff", origin());
    EXPECT_EQ(forged.status(), 401);
  }
  for (const std::string& foreign :
       std::vector<std::string>{"http://evil.example", "http://127.0.0.1:1",
                                "https://127.0.0.1:" + std::to_string(port), "null"}) {
    WsClient hijack(port, cookie, foreign);
    EXPECT_EQ(hijack.status(), 403) << foreign;
    EXPECT_TRUE(contains(hijack.answer().body, "the station's own page")) << hijack.answer().body;
  }
  {
    WsClient no_origin(port, cookie, "");
    EXPECT_EQ(no_origin.status(), 403);
  }
  EXPECT_EQ(station->stats().refused_origin, 5u);
  EXPECT_EQ(station->stats().sessions, 0u);
  WsClient good(port, cookie, origin());
  ASSERT_EQ(good.status(), 101);
  EXPECT_FALSE(good.next_of_type("hello").is_null());
}

TEST_F(StationSession, HelloCarriesTheCommandTableAndItsCompletions) {
  json h;
  auto ws = page(&h);
  EXPECT_EQ(h["session"], "1");
  EXPECT_EQ(h["you_command"], false);
  EXPECT_EQ(h["commander"], "");
  ASSERT_EQ(h["commands"].size(), fms::console::command_table().size());
  for (const json& c : h["commands"])
    if (c["name"] == "pause") {
      EXPECT_EQ(c["authority"], true);
      EXPECT_EQ(c["door"], "service");
    } else if (c["name"] == "status") {
      EXPECT_EQ(c["authority"], false);
    }
  const json& comp = h["completions"];
  EXPECT_EQ(comp["commands"].size(), fms::console::command_table().size());
  EXPECT_EQ(comp["vcl"], json(fms::console::vcl_keywords()));
  EXPECT_EQ(comp["args"]["wait"], json::parse(R"([["done"]])"));
  EXPECT_EQ(comp["args"]["load"], json::parse(R"(["FILE"])"));
  EXPECT_EQ(comp["args"]["vcl"], json::parse(R"(["VCL"])"));
  EXPECT_EQ(comp["args"]["help"], json::parse(R"(["COMMAND"])"));
  EXPECT_EQ(comp["args"]["policy"], json::parse(R"([["load","swap","rollback","show"],"FILE"])"));
  EXPECT_EQ(h["geofence"]["north_max_m"], 500);
  EXPECT_TRUE(h["home"]["lat"].is_number());
}

TEST_F(StationSession, ALineReachesTheServiceButAViewerIsRefusedUntilItTakes) {
  auto ws = page();
  const json status = ws->line("status");
  EXPECT_EQ(status["ok"], true) << status;
  EXPECT_TRUE(status["text"].get<std::string>().starts_with("uav1: empty")) << status;
  EXPECT_EQ(status["state"], "empty");
  const json refused = ws->line("spawn uav2 at 10,0", "");
  EXPECT_EQ(refused["ok"], false);
  EXPECT_EQ(refused["text"],
            "'spawn' refused: this session is a viewer; nobody commands ('take' takes command "
            "authority)");
  EXPECT_EQ(service->call({{"op", "vehicles"}})["vehicles"].size(), 1u);  // it never got there
  const json take = ws->line("take", "");
  EXPECT_EQ(take["ok"], true) << take;
  EXPECT_EQ(take["you_command"], true);
  EXPECT_EQ(take["commander"], "station session 1");
  const json spawned = ws->line("spawn uav2 at 10,0", "");
  EXPECT_EQ(spawned["ok"], true) << spawned;
  EXPECT_EQ(spawned["vehicle"], "uav2");
  const json s = ws->next(5, [](const json& j) {
    return j.value("type", "") == "status" && j["vehicles"].size() == 2;
  });
  ASSERT_FALSE(s.is_null());
  EXPECT_EQ(s["you_command"], true);
  EXPECT_EQ(s["commander"], "station session 1");
  // A line the parser refuses, the service's refusal, help and use.
  EXPECT_EQ(ws->line("stauts")["text"],
            "unknown command 'stauts' (did you mean 'status'?) (help lists the commands)");
  EXPECT_EQ(ws->line("resume")["text"], "uav1: not paused (it is empty)");
  EXPECT_EQ(ws->line("help pause")["text"],
            fms::console::help_text(*fms::console::find_command("pause")));
  const json use = ws->line("use uav2");
  EXPECT_EQ(use["ok"], true);
  EXPECT_EQ(use["vehicle"], "uav2");
  EXPECT_EQ(ws->line("use uav9")["text"], "no vehicle 'uav9' ('vehicles' lists them)");
  EXPECT_EQ(ws->line("watch")["text"],
            "'watch' is the console's own: the page shows the telemetry live");
}

TEST_F(StationSession, TakeAndReleaseFollowTheLinksRulesWithAConsoleOnTheLink) {
  auto link = console(true);
  ASSERT_TRUE(link->commander());
  const std::string link_name = "link " + std::to_string(link->link_id());
  json h;
  auto ws = page(&h);
  EXPECT_EQ(h["commander"], link_name);
  EXPECT_EQ(ws->line("pause")["text"], "'pause' refused: this session is a viewer; " + link_name +
                                           " commands ('take' takes command authority)");
  // The session takes over: the console is told and is telemetry-only from then on.
  const json take = ws->line("take", "");
  EXPECT_EQ(take["you_command"], true) << take;
  EXPECT_TRUE(console_saw([](const json& t) {
    return t.value("kind", "") == "authority" && t.value("why", "") == "took";
  }));
  const json by_console = link->call({{"op", "spawn"}, {"name", "uav3"}, {"at", {20, 0}}});
  EXPECT_EQ(by_console["ok"], false) << by_console;
  EXPECT_TRUE(contains(by_console.value("error", ""), "refused")) << by_console;
  // The console takes it back: the page sees the authority event and its status says so.
  EXPECT_EQ(link->call({{"op", "take"}})["ok"], true);
  const json moved = ws->next(5, [](const json& j) {
    return j.value("type", "") == "event" && j.value("kind", "") == "authority";
  });
  ASSERT_FALSE(moved.is_null());
  const json s = ws->next(5, [&](const json& j) {
    return j.value("type", "") == "status" && j["commander"] == link_name;
  });
  ASSERT_FALSE(s.is_null());
  EXPECT_EQ(s["you_command"], false);
  EXPECT_EQ(ws->line("resume")["ok"], false);
  // A release by one who does not command changes nothing; the commander's does.
  EXPECT_EQ(ws->line("release", "")["you_command"], false);
  EXPECT_TRUE(link->call({{"op", "status"}, {"vehicle", "uav1"}}).value("ok", false));
  EXPECT_EQ(server->commander(), link_name);
  EXPECT_EQ(link->call({{"op", "release"}})["ok"], true);
  EXPECT_EQ(server->commander(), "");
}

TEST_F(StationSession, ACommandingPageThatClosesIsALostLink) {
  auto link = console(false);
  {
    auto ws = page();
    EXPECT_EQ(ws->line("take", "")["you_command"], true);
  }  // the socket closes without a release
  EXPECT_TRUE(console_saw([](const json& t) {
    return t.value("kind", "") == "authority" && t.value("why", "") == "lost";
  }));
  EXPECT_EQ(server->commander(), "");
}

TEST_F(StationSession, StatusArrivesTenTimesASecond) {
  auto ws = page();
  const auto t0 = std::chrono::steady_clock::now();
  int n = 0;
  json last;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(2000)) {
    const json s = ws->next_of_type("status", 1);
    ASSERT_FALSE(s.is_null());
    last = s;
    ++n;
  }
  EXPECT_GE(n, 16);
  EXPECT_LE(n, 24);
  EXPECT_EQ(last["kind"], "status");
  EXPECT_EQ(last["vehicles"][0]["vehicle"], "uav1");
  EXPECT_TRUE(last["vehicles"][0]["position"].is_array());
  EXPECT_EQ(last["you_command"], false);
  EXPECT_TRUE(last["link"]["age_s"].is_number());
  EXPECT_TRUE(last["game"].is_null());
}

TEST_F(StationSession, MalformedMessagesGetAClearErrorAndNothingBreaks) {
  auto ws = page();
  const std::pair<std::string, std::string> cases[] = {
      {"not json", "the message is not JSON"},
      {"[1,2]", "the message must be a JSON object, not an array"},
      {"{}", "the message has no 'type' (line, load, ping)"},
      {R"({"type":7})", "'type' must be a string, not a number"},
      {R"({"type":"lnie","id":3})", "unknown message type 'lnie' (line, load, ping)"},
      {R"({"type":"line","id":4})", "line: no 'text' given"},
      {R"({"type":"line","id":5,"text":5})", "line: 'text' must be a string, not a number"},
      {R"({"type":"line","id":"six","text":"status"})", "'id' must be a number, not a string"},
      {R"({"type":"line","text":"status","vehicle":[1]})",
       "line: 'vehicle' must be a string, not an array"},
      {R"({"type":"load","name":"a.vcl"})",
       "load: give the file's 'text' or its bytes in 'hex', one of them"},
      {R"({"type":"load","name":"a.vclb","hex":"1g"})", "load: 'hex' is not hex (at digit 2)"},
      {R"({"type":"load","name":"../a.vcl","text":"Land"})",
       "load: '../a.vcl' is not a file name (a name without a path or white space)"},
      {R"({"type":"line","text":"   "})", "an empty line ('help' lists the commands)"},
      {std::string(40, '[') + std::string(40, ']'), "the message nests deeper than 32 levels"},
      {"{\"type\":\"line\",\"text\":\"\xff\xfe\"}", "the message is not JSON"},
  };
  for (const auto& [text, why] : cases) {
    ws->send_text(text);
    const json r = ws->next_of_type("reply");
    ASSERT_FALSE(r.is_null()) << text;
    EXPECT_EQ(r["ok"], false) << text;
    EXPECT_EQ(r["error"], why) << text;
    EXPECT_EQ(r["text"], why) << text;
  }
  ws->send_frame(2, "\x01\x02");
  EXPECT_EQ(ws->next_of_type("reply")["error"], "a binary frame is no message: send JSON text");
  // The session goes on: a ping, and a line sent in two fragments.
  ws->send_json({{"type", "ping"}, {"id", 99}, {"t", 1234.5}});
  const json pong = ws->next_of_type("pong");
  EXPECT_EQ(pong["id"], 99);
  EXPECT_EQ(pong["t"], 1234.5);
  ws->send_frame(1, R"({"type":"line","id":100,)", false);
  ws->send_frame(0, R"("vehicle":"uav1","text":"status"})");
  EXPECT_EQ(ws->reply_to(100)["ok"], true);
  // Every case but the empty line (the parser's refusal, as any unknown command's), and the
  // binary frame.
  EXPECT_EQ(station->stats().bad_messages, std::size(cases) - 1 + 1);
}

TEST_F(StationSession, ALineNamingAFileOpensNothingOnTheHost) {
  auto ws = page();
  ws->line("take", "");
  const std::string path = std::string(FMS_SOURCE_DIR) + "/missions/demo.vcl";  // it exists
  EXPECT_EQ(ws->line("load " + path)["text"],
            path +
                ": the station reads no file on the vehicle host: drop the file on a vehicle "
                "instead");
  EXPECT_TRUE(
      contains(ws->line("policy load mine.lua")["text"], "mine.lua: the station reads no file"));
  EXPECT_TRUE(contains(ws->line("peg start --policy lua/greedy.lua", "")["text"],
                       "lua/greedy.lua: the station reads no file"));
  EXPECT_EQ(ws->line("run")["text"], "uav1: nothing loaded ('load FILE' first)");
}

TEST_F(StationSession, ADroppedFileLoadsThroughTheOneLoader) {
  auto ws = page();
  int id = ws->new_id();
  ws->send_json({{"type", "load"},
                 {"id", id},
                 {"vehicle", "uav1"},
                 {"name", "hop.vcl"},
                 {"text", "TakeoffTo (0, 0, -3) abs\nLand\n"}});
  EXPECT_EQ(ws->reply_to(id)["text"],
            "'load' refused: this session is a viewer; nobody commands ('take' takes command "
            "authority)");
  ws->line("take", "");
  id = ws->new_id();
  ws->send_json({{"type", "load"},
                 {"id", id},
                 {"vehicle", "uav1"},
                 {"name", "hop.vcl"},
                 {"text", "TakeoffTo (0, 0, -3) abs\nLand\n"}});
  const json loaded = ws->reply_to(id);
  EXPECT_EQ(loaded["ok"], true) << loaded;
  EXPECT_EQ(loaded["text"], "uav1: loaded hop.vcl (2 instructions); 'run' flies it");
  EXPECT_EQ(loaded["instructions"], 2);
  id = ws->new_id();
  ws->send_json({{"type", "load"},
                 {"id", id},
                 {"vehicle", "uav1"},
                 {"name", "notes.vcl"},
                 {"text", "# nothing to fly\n"}});
  EXPECT_EQ(ws->reply_to(id)["text"], "notes.vcl: no flight command: nothing to fly");
  id = ws->new_id();
  ws->send_json({{"type", "load"},
                 {"id", id},
                 {"vehicle", "uav1"},
                 {"name", "hop.vclb"},
                 {"hex", "1b56434c00"}});
  EXPECT_TRUE(contains(ws->reply_to(id)["text"], "hop.vclb: bad bytecode")) << id;
  // The mission loaded first stays, and flies.
  // The mode's start comes as an event before the reply (which waits for the host to apply it).
  id = ws->new_id();
  ws->send_json({{"type", "line"}, {"id", id}, {"vehicle", "uav1"}, {"text", "run"}});
  const json event = ws->next(10, [](const json& j) {
    return j.value("type", "") == "event" && j.value("kind", "") == "event" &&
           j.value("event", "") == "started";
  });
  ASSERT_FALSE(event.is_null());
  EXPECT_EQ(event["vehicle"], "uav1");
  EXPECT_EQ(event["command"], "TakeoffTo");
  const json run = ws->reply_to(id);
  EXPECT_EQ(run["ok"], true) << run;
}

// The game flown as fast as the host computes.
struct StationGame : StationWorld {
  void SetUp() override {
    speed = 0;
    start();
  }
};

TEST_F(StationGame, IsInTheStatusWithItsMapAndViews) {
  auto ws = page();
  ws->line("take", "");
  const json started = ws->line("peg start --grid 5 --pursuers 1 --max-steps 3", "");
  ASSERT_EQ(started["ok"], true) << started;
  const json s = ws->next(
      10, [](const json& j) { return j.value("type", "") == "status" && !j["game"].is_null(); });
  ASSERT_FALSE(s.is_null());
  EXPECT_EQ(s["game"]["grid"], 5);
  EXPECT_EQ(s["game"]["pursuers"].size(), 1u);
  EXPECT_EQ(s["game"]["view"], 4);
  // Once the pursuer has read its view: the map, and its view the box around its cell, clipped
  // to the grid.
  const json later = ws->next(120, [](const json& j) {
    return j.value("type", "") == "status" && !j["game"].is_null() && !j["game"]["map"].is_null() &&
           !j["game"]["views"].empty();
  });
  ASSERT_FALSE(later.is_null());
  const json& g = later["game"];
  ASSERT_EQ(g["map"].size(), 25u);
  double sum = 0;
  for (const json& p : g["map"]) sum += p.get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-9);
  const json& cell = g["pursuers"][0]["cell"];
  const json& box = g["views"][0];
  EXPECT_EQ(box[0][0], std::max(1, cell[0].get<int>() - 4));
  EXPECT_EQ(box[0][1], std::max(1, cell[1].get<int>() - 4));
  EXPECT_EQ(box[1][0], std::min(5, cell[0].get<int>() + 4));
  EXPECT_EQ(box[1][1], std::min(5, cell[1].get<int>() + 4));
  EXPECT_TRUE(g["seen"].is_boolean());
  // A 5 x 5 grid seen from anywhere with a view of 4 cells: the evader is always in view.
  EXPECT_EQ(g["seen"], true);
  ASSERT_TRUE(g["north_west_m"].is_array());
  EXPECT_DOUBLE_EQ(g["north_west_m"][0].get<double>(), 25.0);  // 5 cells of 10 m about 0,0
  EXPECT_DOUBLE_EQ(g["north_west_m"][1].get<double>(), -25.0);
}

// A station that takes messages of at most 1000 bytes, and closes a page silent for 1 s.
struct StationLimits : StationWorld {
  void SetUp() override {
    fms::station::StationOptions o;
    o.max_message_bytes = 1000;
    o.idle_timeout_s = 1;
    start(o);
  }
};

TEST_F(StationLimits, APageSilentForTheIdleTimeIsClosedAndOneThatPingsIsNot) {
  auto silent = page();
  auto pinging = page();
  const auto t0 = std::chrono::steady_clock::now();
  bool closed = false;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    pinging->send_json({{"type", "ping"}, {"id", 1}, {"t", 0}});
    EXPECT_FALSE(pinging->next_of_type("pong", 1).is_null());
    if (!closed)
      closed = silent->next(0.2, [](const json&) { return false; }).is_null() &&
               !silent->close_payload().empty();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  ASSERT_TRUE(closed);
  EXPECT_EQ(silent->close_payload().substr(2),
            "silent for more than 1 s (a page pings every second)");
  EXPECT_EQ(pinging->line("status")["ok"], true);
}

TEST_F(StationLimits, AMessageOverTheLimitClosesTheSocketWith1009) {
  auto ws = page();
  ws->send_json({{"type", "line"}, {"text", std::string(2000, 'x')}});
  EXPECT_TRUE(ws->next(5, [](const json&) { return false; }).is_null());
  ASSERT_GE(ws->close_payload().size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(ws->close_payload()[0]) * 256 +
                static_cast<unsigned char>(ws->close_payload()[1]),
            1009);
  // The station goes on for the others.
  auto other = page();
  EXPECT_EQ(other->line("status")["ok"], true);
}

}  // namespace
