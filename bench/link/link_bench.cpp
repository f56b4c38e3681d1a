// link_bench [--json] [--calls N] [--clients N] [--seconds S] [--mission FILE]
//            [--fly-seconds S]: measures the link on loopback.
//  1. Command round trip: one commanding console sends N requests one after the other and
//     waits for each reply (frame, HMAC both ways, TCP, the server's poll loop); median and
//     99th percentile, for a link-level ping and for a request the service answers.
//  2. Fan-out: N telemetry consoles attached while the server sends its snapshot at 10 Hz and
//     an event stream; how many messages each got, gaps in the server's sequence, and the
//     round trip measured again meanwhile. The service behind the server answers at once
//     (this measures the link, not the vehicles).
//  3. The control loop while a mission flies: `fms serve`'s own service (console::HostService
//     on a vehicle host with the NMPC, at real time) behind the server, flying the mission for
//     --fly-seconds, first with no console attached, then with N telemetry consoles at 10 Hz.
//     Per tick, the host's compute time (from the tick's start to its last observer: sequencer,
//     NMPC solve, observers) and the pacing lateness (how late the tick started against real
//     time: the loop's jitter); p50, p99 and max of each, and the ticks that overran the 50 ms
//     control period.
//  4. With --station: the web station's variant of 3 (runtime/station, docs/station.md): N
//     vehicles (--vehicles, 8) each fly the mission (default missions/relative.vcl, a relative
//     one) from its own spot 40 m apart, telemetry at 10 Hz, first with the station serving no
//     page, then with P pages (--pages, 20) logged in and reading every status and event over
//     WebSockets (the tests' raw client, tests/station/ws_client.h). Only this part runs.
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "compiler/loader/loader.h"
#include "console/service.h"
#include "host/host.h"
#include "link/client.h"
#include "link/server.h"
#include "station/station.h"
#include "station/ws_client.h"

namespace fl = fms::link;
using nlohmann::json;

namespace {

class EchoService : public fl::Service {
 public:
  void handle(const json& request, fl::Respond respond) override {
    respond({{"ok", true}, {"echo", request.value("n", 0)}});
  }
  bool needs_authority(const std::string& op) const override { return op != "echo"; }
  json snapshot() override {
    // About the size of a two-vehicle status snapshot.
    json vehicles = json::array();
    for (int i = 0; i < 2; ++i)
      vehicles.push_back({{"name", "uav" + std::to_string(i + 1)},
                          {"state", "running"},
                          {"mode", "FlyTo"},
                          {"line", 12},
                          {"position", {10.25, -3.5, -8.0}},
                          {"velocity", {2.0, 0.1, 0.0}},
                          {"heading_deg", 45.0},
                          {"t", 12.35}});
    return {{"kind", "status"}, {"vehicles", vehicles}};
  }
  std::vector<json> take_events() override {
    std::lock_guard lock(mutex_);
    return std::exchange(events_, {});
  }
  fl::FailsafeReport on_command_link_lost(const std::string&, double) override { return {}; }
  fl::FailsafeReport on_failsafe_timeout() override { return {}; }
  void set_wake(std::function<void()> wake) override {
    std::lock_guard lock(mutex_);
    wake_ = std::move(wake);
  }
  void push(json e) {
    std::lock_guard lock(mutex_);
    events_.push_back(std::move(e));
    if (wake_) wake_();
  }

 private:
  std::mutex mutex_;
  std::vector<json> events_;
  std::function<void()> wake_;
};

struct Stats {
  double median_ms = 0, p99_ms = 0, max_ms = 0;
};

Stats round_trips(fl::Client& c, int calls, const char* op) {
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(calls));
  for (int i = 0; i < calls; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const json r = c.call({{"op", op}, {"n", i}});
    const auto t1 = std::chrono::steady_clock::now();
    if (!r.value("ok", false)) {
      std::fprintf(stderr, "link_bench: %s refused: %s\n", op, r.dump().c_str());
      std::exit(1);
    }
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  Stats s;
  s.median_ms = ms[ms.size() / 2];
  s.p99_ms = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  s.max_ms = ms.back();
  return s;
}

json to_json(const Stats& s) {
  return {{"median_ms", s.median_ms}, {"p99_ms", s.p99_ms}, {"max_ms", s.max_ms}};
}

json percentiles(std::vector<double> ms) {
  if (ms.empty()) return {{"p50_ms", nullptr}, {"p99_ms", nullptr}, {"max_ms", nullptr}};
  std::sort(ms.begin(), ms.end());
  return {{"p50_ms", ms[ms.size() / 2]},
          {"p99_ms", ms[std::min(ms.size() - 1, ms.size() * 99 / 100)]},
          {"max_ms", ms.back()}};
}

// The CPU time this process has used, user and system, every thread.
double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

// Times every host tick on the control thread: compute from before_tick to after_tick, and
// the tick's start against the real-time schedule set by the first tick.
class TickTimer : public fms::host::Observer {
 public:
  void before_tick(fms::host::VehicleHost&, double t_s) override {
    const auto now = std::chrono::steady_clock::now();
    if (ticks_ == 0) {
      wall0_ = now;
      t0_ = t_s;
    } else {
      const auto due = wall0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(t_s - t0_));
      lateness_ms_.push_back(std::chrono::duration<double, std::milli>(now - due).count());
    }
    start_ = now;
    ++ticks_;
  }
  void after_tick(const fms::host::VehicleHost&) override {
    compute_ms_.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
            .count());
  }
  // Read after the host has stopped.
  json report(double period_ms) const {
    std::size_t overruns = 0;
    for (double ms : compute_ms_) overruns += ms > period_ms;
    return {{"ticks", compute_ms_.size()},
            {"tick_compute", percentiles(compute_ms_)},
            {"tick_lateness", percentiles(lateness_ms_)},
            {"ticks_over_period", overruns}};
  }

 private:
  std::uint64_t ticks_ = 0;
  std::chrono::steady_clock::time_point wall0_, start_;
  double t0_ = 0;
  std::vector<double> compute_ms_, lateness_ms_;
};

// Pages of the web station, each reading every message on a thread of its own.
class Pages {
 public:
  Pages(fms::station::Station& station, const fl::Key& key, int pages) {
    namespace st = fms::station::test;
    for (int i = 0; i < pages; ++i) {
      const st::HttpAnswer login =
          st::http_get(station.port(), "/?token=" + fms::station::login_token(key));
      auto ws =
          std::make_unique<st::WsClient>(station.port(), st::cookie_of(login),
                                         "http://127.0.0.1:" + std::to_string(station.port()));
      if (ws->status() != 101) {
        std::fprintf(stderr, "link_bench: a station page was refused (HTTP %d)\n", ws->status());
        std::exit(1);
      }
      statuses_.push_back(std::make_unique<std::atomic<std::uint64_t>>(0));
      readers_.emplace_back([this, ws = std::move(ws), n = statuses_.back().get()] {
        int k = 0;
        while (!done_) {
          const auto f = ws->next_frame(0.2);
          if (f && f->opcode == 1 && f->payload.find("\"type\":\"status\"") != std::string::npos)
            ++*n;
          // A ping each second, as the page sends.
          if (++k % 5 == 0) ws->send_json({{"type", "ping"}, {"id", k}, {"t", k}});
        }
      });
    }
  }
  ~Pages() {
    done_ = true;
    for (std::thread& t : readers_) t.join();
  }
  std::uint64_t min_statuses() const {
    std::uint64_t m = ~0ull;
    for (const auto& n : statuses_) m = std::min<std::uint64_t>(m, n->load());
    return statuses_.empty() ? 0 : m;
  }

 private:
  std::atomic<bool> done_{false};
  std::vector<std::unique_ptr<std::atomic<std::uint64_t>>> statuses_;
  std::vector<std::thread> readers_;
};

// One flight of the mission at real time behind a server, with `clients` telemetry consoles.
// With `vehicles` > 1, vehicle i flies it from (0, 40 i) (a relative mission); with `pages` >= 0
// the web station serves too, with that many pages reading it.
json control_loop(const std::string& mission, double fly_s, int clients, const fl::Key& key,
                  int vehicles = 1, int pages = -1) {
  const fms::profile::VehicleProfile profile;
  fms::host::VehicleHost host;
  for (int i = 0; i < vehicles; ++i) {
    fms::loader::LoadOptions options(profile);
    if (vehicles > 1) {
      options.start.y = 40.0 * i;
      options.start.position_given = true;
    }
    fms::loader::LoadedMission m = fms::loader::load_mission_file(mission, options);
    if (!m.ok) {
      std::fprintf(
          stderr, "link_bench: %s: %s\n", mission.c_str(),
          m.error.empty() ? "rejected (see `fms fly` for the diagnostics)" : m.error.c_str());
      std::exit(1);
    }
    fms::host::VehicleSpec spec;
    spec.name = vehicles > 1 ? "bench" + std::to_string(i + 1) : "bench";
    spec.start =
        vehicles > 1 ? Eigen::Vector2d(0, 40.0 * i) : fms::loader::default_start(m.program);
    spec.program = std::move(m.program);
    spec.profile = profile;
    if (const fms::Result<std::size_t> added = host.add_vehicle(std::move(spec)); !added) {
      std::fprintf(stderr, "link_bench: %s\n", added.error().text().c_str());
      std::exit(1);
    }
  }
  TickTimer timer;
  host.add_observer(&timer);  // before the service starts the host's thread
  std::uint64_t min_msgs = ~0ull, skipped = 0, page_statuses = 0, station_skipped = 0;
  double cpu_s = 0;
  {
    fms::console::ServiceOptions so;
    so.speed = 1.0;
    fms::console::HostService service(host, so);
    fl::ServerOptions sv;
    sv.key = key;
    fl::Server server(service, sv);
    std::unique_ptr<fms::station::Station> station;
    std::unique_ptr<Pages> readers;
    if (pages >= 0) {
      fms::station::StationOptions wo;
      wo.key = key;
      wo.game = [&service] { return service.game_view(); };
      station = std::make_unique<fms::station::Station>(service, server, wo);
      readers = std::make_unique<Pages>(*station, key, pages);
    }
    std::vector<std::unique_ptr<std::atomic<std::uint64_t>>> seen;
    std::vector<std::unique_ptr<fl::Client>> watchers;
    for (int i = 0; i < clients; ++i) {
      seen.push_back(std::make_unique<std::atomic<std::uint64_t>>(0));
      fl::ClientOptions wo;
      wo.port = server.port();
      wo.key = key;
      wo.command = false;
      wo.on_telemetry = [n = seen.back().get()](const json&) { ++*n; };
      watchers.push_back(std::make_unique<fl::Client>(wo));
    }
    const double cpu0 = cpu_seconds();
    std::this_thread::sleep_for(std::chrono::duration<double>(fly_s));
    cpu_s = cpu_seconds() - cpu0;
    for (auto& w : watchers) w->close(false);
    for (const auto& n : seen) min_msgs = std::min<std::uint64_t>(min_msgs, n->load());
    skipped = server.stats().telemetry_skipped;
    if (station) {
      page_statuses = readers->min_statuses();
      readers.reset();
      const fms::station::StationStats st = station->stats();
      station_skipped = st.status_skipped;
      station->stop();
    }
    server.stop();
  }  // the service stops the host's thread
  json r = timer.report(host.step_s() * 1000);
  r["clients"] = clients;
  r["flown_s"] = host.time_s();
  r["messages_per_client_min"] = clients > 0 ? json(min_msgs) : json(nullptr);
  r["telemetry_skipped"] = skipped;
  r["vehicles"] = vehicles;
  r["cpu_s"] = cpu_s;  // the process's CPU time during the flight: every thread, pages' too
  if (pages >= 0) {
    r["station_pages"] = pages;
    r["statuses_per_page_min"] = pages > 0 ? json(page_statuses) : json(nullptr);
    r["station_status_skipped"] = station_skipped;
  }
  return r;
}

// "control loop, WHO, N ticks: compute p50 ... ms; lateness ...; K ticks over 50 ms".
void print_control_loop(const std::string& who, const json& c) {
  const json& tc = c["tick_compute"];
  const json& tl = c["tick_lateness"];
  std::printf(
      "control loop, %s, %zu ticks: compute p50 %.2f p99 %.2f max %.2f ms;"
      " lateness p50 %.2f p99 %.2f max %.2f ms; %zu ticks over 50 ms\n",
      who.c_str(), c["ticks"].get<std::size_t>(), tc["p50_ms"].get<double>(),
      tc["p99_ms"].get<double>(), tc["max_ms"].get<double>(), tl["p50_ms"].get<double>(),
      tl["p99_ms"].get<double>(), tl["max_ms"].get<double>(),
      c["ticks_over_period"].get<std::size_t>());
}

}  // namespace

int main(int argc, char** argv) {
  bool as_json = false;
  int calls = 2000, clients = 50;
  double seconds = 5, fly_seconds = 30;
  std::string mission;
  bool station = false;
  int vehicles = 8, pages = 20;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json") {
      as_json = true;
    } else if (a == "--calls" && i + 1 < argc) {
      calls = std::max(10, std::atoi(argv[++i]));
    } else if (a == "--clients" && i + 1 < argc) {
      clients = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--seconds" && i + 1 < argc) {
      seconds = std::max(1.0, std::atof(argv[++i]));
    } else if (a == "--fly-seconds" && i + 1 < argc) {
      fly_seconds = std::max(1.0, std::atof(argv[++i]));
    } else if (a == "--mission" && i + 1 < argc) {
      mission = argv[++i];
    } else if (a == "--station") {
      station = true;
    } else if (a == "--vehicles" && i + 1 < argc) {
      vehicles = std::clamp(std::atoi(argv[++i]), 1, 12);
    } else if (a == "--pages" && i + 1 < argc) {
      pages = std::clamp(std::atoi(argv[++i]), 0, 32);
    } else {
      std::fprintf(stderr,
                   "usage: link_bench [--json] [--calls N] [--clients N] [--seconds S]\n"
                   "                  [--mission FILE] [--fly-seconds S]\n"
                   "       link_bench --station [--json] [--vehicles N] [--pages P]\n"
                   "                  [--mission FILE] [--fly-seconds S]\n");
      return a == "--help" ? 0 : 2;
    }
  }
  if (mission.empty())
    mission =
        std::string(FMS_SOURCE_DIR) + (station ? "/missions/relative.vcl" : "/missions/demo.vcl");
  fl::Key key{};
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(i * 13 + 5);
  if (station) {
    // The control loop with the web station: no page, then `pages` pages.
    const json quiet = control_loop(mission, fly_seconds, 0, key, vehicles, 0);
    const json watched = control_loop(mission, fly_seconds, 0, key, vehicles, pages);
    const json out = {{"station",
                       {{"mission", mission},
                        {"period_ms", 50.0},
                        {"vehicles", vehicles},
                        {"no_pages", quiet},
                        {"with_pages", watched}}}};
    if (as_json) {
      std::printf("%s\n", out.dump().c_str());
      return 0;
    }
    for (const json* c : {&quiet, &watched}) {
      char who[64];
      std::snprintf(who, sizeof who, "%d vehicles, %d station pages", vehicles,
                    (*c)["station_pages"].get<int>());
      print_control_loop(who, *c);
      std::printf("  (%.1f CPU s used by the process meanwhile)\n", (*c)["cpu_s"].get<double>());
    }
    if (pages > 0)
      std::printf(
          "each page got at least %llu statuses in %.0f s (%llu skipped for a slow page)\n",
          static_cast<unsigned long long>(watched["statuses_per_page_min"].get<std::uint64_t>()),
          fly_seconds,
          static_cast<unsigned long long>(watched["station_status_skipped"].get<std::uint64_t>()));
    return 0;
  }
  EchoService service;
  fl::ServerOptions so;
  so.key = key;
  fl::Server server(service, so);
  fl::ClientOptions co;
  co.port = server.port();
  co.key = key;
  fl::Client commander(co);

  (void)round_trips(commander, 100, "echo");  // warm up
  const Stats ping = round_trips(commander, calls, "ping");
  const Stats echo = round_trips(commander, calls, "echo");

  struct Seen {
    std::atomic<std::uint64_t> messages{0}, gaps{0}, last{0};
  };
  std::vector<std::unique_ptr<Seen>> seen;
  std::vector<std::unique_ptr<fl::Client>> watchers;
  for (int i = 0; i < clients; ++i) {
    seen.push_back(std::make_unique<Seen>());
    fl::ClientOptions wo = co;
    wo.command = false;
    wo.on_telemetry = [s = seen.back().get()](const json& j) {
      const std::uint64_t seq = j.value("seq", std::uint64_t{0});
      const std::uint64_t last = s->last.exchange(seq);
      if (last != 0 && seq != last + 1) ++s->gaps;
      ++s->messages;
    };
    watchers.push_back(std::make_unique<fl::Client>(wo));
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto end = t0 + std::chrono::duration<double>(seconds);
  // Events at 20 Hz besides the 10 Hz snapshots, while the commander keeps measuring.
  std::atomic<bool> done{false};
  std::thread events([&] {
    int n = 0;
    while (!done) {
      service.push({{"kind", "event"}, {"event", "mode_started"}, {"n", ++n}});
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  Stats loaded;
  int loaded_calls = 0;
  std::vector<Stats> parts;
  while (std::chrono::steady_clock::now() < end) {
    parts.push_back(round_trips(commander, 50, "echo"));
    loaded_calls += 50;
  }
  done = true;
  events.join();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::sort(parts.begin(), parts.end(),
            [](const Stats& a, const Stats& b) { return a.median_ms < b.median_ms; });
  loaded.median_ms = parts[parts.size() / 2].median_ms;
  for (const Stats& p : parts) {
    loaded.p99_ms = std::max(loaded.p99_ms, p.p99_ms);
    loaded.max_ms = std::max(loaded.max_ms, p.max_ms);
  }
  std::uint64_t min_msgs = ~0ull, max_msgs = 0, gaps = 0;
  for (const auto& s : seen) {
    min_msgs = std::min<std::uint64_t>(min_msgs, s->messages);
    max_msgs = std::max<std::uint64_t>(max_msgs, s->messages);
    gaps += s->gaps;
  }
  const fl::ServerStats st = server.stats();
  json out = {{"round_trip_ping", to_json(ping)},
              {"round_trip_request", to_json(echo)},
              {"calls", calls},
              {"fanout",
               {{"clients", clients},
                {"seconds", elapsed},
                {"messages_per_client_min", min_msgs},
                {"messages_per_client_max", max_msgs},
                {"messages_per_client_per_s", static_cast<double>(min_msgs) / elapsed},
                {"sequence_gaps", gaps},
                {"telemetry_skipped", st.telemetry_skipped},
                {"round_trip_request_meanwhile",
                 {{"median_of_medians_ms", loaded.median_ms},
                  {"worst_p99_ms", loaded.p99_ms},
                  {"max_ms", loaded.max_ms},
                  {"calls", loaded_calls}}}}}};
  for (auto& w : watchers) w->close(false);
  commander.close(true);
  watchers.clear();
  server.stop();
  // The control loop flying a mission, alone, then with the telemetry consoles.
  const json quiet = control_loop(mission, fly_seconds, 0, key);
  const json watched = control_loop(mission, fly_seconds, clients, key);
  out["control_loop"] = {
      {"mission", mission}, {"period_ms", 50.0}, {"no_clients", quiet}, {"with_clients", watched}};
  if (as_json) {
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::printf("round trip, link-level ping:  median %.3f ms, p99 %.3f ms (%d calls)\n",
                ping.median_ms, ping.p99_ms, calls);
    std::printf("round trip, service request:  median %.3f ms, p99 %.3f ms\n", echo.median_ms,
                echo.p99_ms);
    std::printf(
        "fan-out to %d consoles for %.1f s: %llu..%llu messages each (%.1f/s), %llu gaps, "
        "%llu skipped\n",
        clients, elapsed, static_cast<unsigned long long>(min_msgs),
        static_cast<unsigned long long>(max_msgs), static_cast<double>(min_msgs) / elapsed,
        static_cast<unsigned long long>(gaps),
        static_cast<unsigned long long>(st.telemetry_skipped));
    std::printf("round trip meanwhile: median %.3f ms, worst p99 %.3f ms\n", loaded.median_ms,
                loaded.p99_ms);
    for (const json* c : {&quiet, &watched})
      print_control_loop(std::to_string((*c)["clients"].get<int>()) + " telemetry consoles", *c);
  }
  return 0;
}
