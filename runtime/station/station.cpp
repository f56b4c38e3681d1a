// The web station (station.h, docs/station.md): civetweb's handlers, the log-ins, the sessions
// and their writers, the 10 Hz status and the link server's events.
#include "station/station.h"

#include <arpa/inet.h>
#include <civetweb.h>
#include <openssl/crypto.h>
#include <openssl/rand.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "station/assets.h"
#include "station/protocol.h"

namespace fms::station {

using nlohmann::json;

namespace {

constexpr const char* kCookie = "fms_session";
constexpr const char* kLoginLabel = "fms station login";
constexpr int kLogBudgetPerSecond = 20;  // refusal lines a second; the rest are counted only

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Compact JSON; a string that is not UTF-8 (a service's text quoting a binary file) is repaired,
// never thrown on.
std::string text_of(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

bool same_secret(const std::string& a, const std::string& b) {
  return a.size() == b.size() && CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::string random_id() {
  std::uint8_t bytes[16];
  if (RAND_bytes(bytes, sizeof bytes) != 1)
    throw std::runtime_error("station: no random bytes for a session (OpenSSL RAND_bytes)");
  return link::to_hex(bytes);
}

std::string peer_of(const mg_connection* c) {
  const mg_request_info* ri = mg_get_request_info(c);
  return ri ? std::string(ri->remote_addr) + ":" + std::to_string(ri->remote_port) : "?";
}

const char* header(const mg_connection* c, const char* name) {
  const char* v = mg_get_header(c, name);
  return v ? v : "";
}

const char* reason(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 303:
      return "See Other";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    default:
      return "Service Unavailable";
  }
}

// One whole HTTP answer; the connection closes after it.
int respond(mg_connection* c, int status, std::string_view type, std::string_view body,
            const std::string& headers = {}, bool head = false) {
  mg_printf(c,
            "HTTP/1.1 %d %s\r\nContent-Type: %.*s\r\nContent-Length: %zu\r\n"
            "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n"
            "X-Frame-Options: DENY\r\nReferrer-Policy: no-referrer\r\n%sConnection: close\r\n\r\n",
            status, reason(status), static_cast<int>(type.size()), type.data(), body.size(),
            headers.c_str());
  if (!head && !body.empty()) mg_write(c, body.data(), body.size());
  return status;
}

int respond_text(mg_connection* c, int status, const std::string& text, bool head = false) {
  return respond(c, status, "text/plain; charset=utf-8", text + "\n", {}, head);
}

}  // namespace

Result<HttpAddress> parse_http_address(std::string_view text) {
  const std::string quoted = "'" + std::string(text) + "': ";
  HttpAddress a;
  const std::size_t colon = text.rfind(':');
  const std::string_view port = colon == std::string_view::npos ? text : text.substr(colon + 1);
  if (colon != std::string_view::npos) {
    a.bind = std::string(text.substr(0, colon));
    in_addr parsed{};
    if (::inet_pton(AF_INET, a.bind.c_str(), &parsed) != 1)
      return fail(quoted + "the address must be an IPv4 address such as 127.0.0.1, not '" + a.bind +
                  "' (ADDR:PORT)");
  }
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value > 65535)
    return fail(quoted + "the port must be a number from 0 to 65535, not '" + std::string(port) +
                "' (ADDR:PORT)");
  a.port = static_cast<std::uint16_t>(value);
  return a;
}

std::string login_token(const link::Key& key) {
  const std::string_view label = kLoginLabel;
  return link::to_hex(link::hmac(
      key, std::span(reinterpret_cast<const std::uint8_t*>(label.data()), label.size())));
}

struct Station::Impl {
  // One WebSocket: a party of the command authority, and a writer thread of its own, so that a
  // page that reads slowly holds up nobody else.
  struct Session {
    int number = 0;
    std::uint32_t party = 0;
    std::string peer;
    mg_connection* conn = nullptr;
    std::size_t max_queued = 0;
    std::atomic<double> heard_s{0};
    std::string partial;  // a fragmented message's frames so far
    int partial_opcode = 0;

    std::mutex mutex;  // guards what follows
    std::condition_variable changed;
    std::deque<std::string> queue;  // hello, events, replies, pongs, in order
    std::size_t queued = 0;         // their bytes
    std::string status;             // the newest status not yet written
    std::string close_why;          // close the WebSocket with this reason
    bool ending = false;            // the writer stops
    bool broken = false;            // a write failed: nothing more is written
    std::thread writer;

    // Queues a message; false if the page has not read for so long that it is being closed.
    bool push(std::string text) {
      {
        std::lock_guard lock(mutex);
        if (broken || !close_why.empty()) return false;
        if (queued + text.size() > max_queued) {
          close_why = "the page does not read: " + std::to_string(queued) + " bytes queued";
          queue.clear();
          queued = 0;
        } else {
          queued += text.size();
          queue.push_back(std::move(text));
        }
      }
      changed.notify_one();
      return true;
    }
    // Closes the WebSocket (code 1008, `why`), after what is queued is dropped.
    void close(std::string why) {
      {
        std::lock_guard lock(mutex);
        if (!close_why.empty() || broken) return;
        close_why = std::move(why);
        queue.clear();
        queued = 0;
      }
      changed.notify_one();
    }
    // Replaces the status waiting to be written; true if one was waiting (skipped).
    bool set_status(std::string text) {
      bool skipped = false;
      {
        std::lock_guard lock(mutex);
        skipped = !status.empty();
        status = std::move(text);
      }
      changed.notify_one();
      return skipped;
    }
    void write_loop() {
      std::unique_lock lock(mutex);
      for (;;) {
        changed.wait(lock, [&] {
          return ending || (!broken && (!queue.empty() || !status.empty() || !close_why.empty()));
        });
        if (ending) return;
        if (!close_why.empty()) {
          // Close code 1008 (policy violation), then the reason.
          std::string payload = "\x03\xf0" + close_why.substr(0, 120);
          broken = true;
          lock.unlock();
          mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE, payload.data(),
                             payload.size());
          lock.lock();
          continue;
        }
        std::string out;
        if (!queue.empty()) {
          out = std::move(queue.front());
          queue.pop_front();
          queued -= out.size();
        } else {
          out = std::exchange(status, {});
        }
        lock.unlock();
        const int written =
            mg_websocket_write(conn, MG_WEBSOCKET_OPCODE_TEXT, out.data(), out.size());
        lock.lock();
        if (written <= 0) broken = true;
      }
    }
    void end() {
      {
        std::lock_guard lock(mutex);
        ending = true;
      }
      changed.notify_one();
      if (writer.joinable()) writer.join();
    }
  };

  // What the link server's listener reaches: the station while it runs, nothing after stop()
  // (the listener is never removed from the server).
  struct Feed {
    std::mutex mutex;
    Impl* station = nullptr;
  };

  Impl(link::Service& service_, link::Server& server_, StationOptions options)
      : service(service_),
        server(server_),
        opt(std::move(options)),
        token(login_token(opt.key)),
        hello(hello_json(opt.profile)) {}

  link::Service& service;
  link::Server& server;
  StationOptions opt;
  const std::string token;
  const json hello;
  mg_context* ctx = nullptr;
  std::uint16_t port = 0;
  std::shared_ptr<Feed> feed = std::make_shared<Feed>();

  mutable std::mutex mutex;  // guards what follows; never held while calling the server
  std::deque<std::string> logins;
  std::map<const mg_connection*, std::shared_ptr<Session>> sessions;
  int next_session = 0;
  std::vector<std::string> vehicles;  // in the last status
  StationStats stats;
  double log_second = 0;
  int log_lines = 0;
  std::uint64_t log_left_out = 0;

  struct Inbound {
    std::weak_ptr<Session> session;
    std::string text;
  };
  std::mutex inbox_mutex;  // guards what follows
  std::condition_variable inbox_changed;
  std::deque<Inbound> inbox;
  std::size_t inbox_bytes = 0;
  bool inbox_stopping = false;
  std::thread dispatcher;

  std::mutex tick_mutex;
  std::condition_variable tick;
  bool stopping = false;
  std::thread ticker;

  void log(const std::string& line) {
    if (opt.log) opt.log("station: " + line);
  }
  // A refusal's line, within a budget a second, so that a flood of requests cannot flood the
  // log; the counters have them all.
  void log_refusal(const std::string& line) {
    const double now = steady_now();
    std::uint64_t left_out = 0;
    {
      std::lock_guard lock(mutex);
      if (now - log_second >= 1) {
        left_out = std::exchange(log_left_out, 0);
        log_second = now;
        log_lines = 0;
      }
      if (log_lines >= kLogBudgetPerSecond) {
        ++log_left_out;
        return;
      }
      ++log_lines;
    }
    if (left_out > 0)
      log(std::to_string(left_out) +
          " more refusals left out in the last second (the counters "
          "have them)");
    log(line);
  }

  bool logged_in(const mg_connection* c) const {
    char value[64];
    const char* cookies = mg_get_header(c, "Cookie");
    if (!cookies || mg_get_cookie(cookies, kCookie, value, sizeof value) <= 0) return false;
    const std::string id = value;
    std::lock_guard lock(mutex);
    bool found = false;
    for (const std::string& l : logins) found = same_secret(l, id) || found;
    return found;
  }

  int request(mg_connection* c) {
    const mg_request_info* ri = mg_get_request_info(c);
    const std::string method = ri->request_method ? ri->request_method : "";
    const std::string uri = ri->local_uri ? ri->local_uri : "/";
    const bool head = method == "HEAD";
    if (method != "GET" && !head)
      return respond(c, 405, "text/plain; charset=utf-8", "only GET and HEAD\n",
                     "Allow: GET, HEAD\r\n");
    if (ri->query_string) {
      char given[160];
      const int n =
          mg_get_var(ri->query_string, std::strlen(ri->query_string), "token", given, sizeof given);
      if (n != -1) {
        if (n < 0 || !same_secret(given, token)) {
          {
            std::lock_guard lock(mutex);
            ++stats.refused_token;
          }
          log_refusal("refused " + peer_of(c) + ": wrong log-in token");
          return respond_text(c, 403, "wrong log-in token: use the URL fms serve printed", head);
        }
        const std::string id = random_id();
        {
          std::lock_guard lock(mutex);
          logins.push_back(id);
          while (logins.size() > std::max<std::size_t>(1, opt.max_logins)) logins.pop_front();
          ++stats.logins;
        }
        log("log-in from " + peer_of(c));
        return respond(c, 303, "text/plain; charset=utf-8", "logged in\n",
                       "Location: /\r\nSet-Cookie: " + std::string(kCookie) + "=" + id +
                           "; HttpOnly; SameSite=Strict; Path=/\r\n",
                       head);
      }
    }
    if (!logged_in(c)) {
      {
        std::lock_guard lock(mutex);
        ++stats.refused_no_login;
      }
      log_refusal("refused " + peer_of(c) + ": " + uri + " without a log-in");
      return respond_text(c, 401,
                          "log in with the URL fms serve printed (fms serve: station http://" +
                              std::string(header(c, "Host")) + "/?token=...)",
                          head);
    }
    if (uri == "/ws")
      return respond_text(c, 400, "/ws is the WebSocket: it needs an upgrade", head);
    const std::string path = uri == "/" ? "/index.html" : uri;
    for (const Asset& a : assets()) {
      if (a.path != path) continue;
      const std::string csp =
          a.type.starts_with("text/html")
              ? "Content-Security-Policy: default-src 'self'; connect-src 'self'; img-src 'self' "
                "data:; frame-ancestors 'none'\r\n"
              : "";
      return respond(c, 200, a.type, a.bytes, csp, head);
    }
    return respond_text(c, 404, "no " + uri + " here", head);
  }

  // Before the upgrade: the session cookie, the Origin, room for one more.
  int ws_connect(const mg_connection* cc) {
    auto* c = const_cast<mg_connection*>(cc);  // civetweb lets the handler answer on it
    if (!logged_in(c)) {
      {
        std::lock_guard lock(mutex);
        ++stats.refused_no_login;
      }
      log_refusal("refused " + peer_of(c) + ": /ws without a log-in");
      respond_text(c, 401, "log in with the URL fms serve printed");
      return 1;
    }
    const std::string origin = header(c, "Origin"), host = header(c, "Host");
    if (host.empty() || origin != "http://" + host) {
      {
        std::lock_guard lock(mutex);
        ++stats.refused_origin;
      }
      log_refusal("refused " + peer_of(c) + ": /ws from origin '" + origin +
                  "' (the page is http://" + host + ")");
      respond_text(c, 403,
                   "the WebSocket is for the station's own page (Origin http://" + host + ")");
      return 1;
    }
    std::lock_guard lock(mutex);
    if (sessions.size() >= opt.max_sessions) {
      ++stats.refused_full;
      respond_text(c, 503, "station full: " + std::to_string(sessions.size()) + " pages open");
      return 1;
    }
    return 0;
  }

  void ws_ready(mg_connection* c) {
    auto s = std::make_shared<Session>();
    {
      std::lock_guard lock(mutex);
      s->number = ++next_session;
    }
    s->conn = c;
    s->peer = peer_of(c);
    s->max_queued = opt.max_queued_bytes;
    s->heard_s = steady_now();
    s->party = server.open_party("station session " + std::to_string(s->number));
    json h = hello;
    h["session"] = std::to_string(s->number);
    h["you_command"] = server.commands(s->party);
    h["commander"] = server.commander();
    s->push(text_of(h));
    mg_set_user_connection_data(c, s.get());
    s->writer = std::thread([s = s.get()] { s->write_loop(); });
    {
      std::lock_guard lock(mutex);
      sessions[c] = s;
      ++stats.sessions;
    }
    log("session " + std::to_string(s->number) + " opened (" + s->peer + ")");
  }

  std::shared_ptr<Session> session_of(const mg_connection* c) const {
    std::lock_guard lock(mutex);
    const auto it = sessions.find(c);
    return it == sessions.end() ? nullptr : it->second;
  }

  int ws_data(mg_connection* c, int bits, const char* data, std::size_t size) {
    const std::shared_ptr<Session> s = session_of(c);
    if (!s) return 0;
    const int opcode = bits & 0x0f;
    const bool fin = (bits & 0x80) != 0;
    if (opcode == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
    if (opcode == MG_WEBSOCKET_OPCODE_PING || opcode == MG_WEBSOCKET_OPCODE_PONG) {
      heard(*s);
      return 1;
    }
    if (opcode != MG_WEBSOCKET_OPCODE_CONTINUATION) {
      s->partial.clear();
      s->partial_opcode = opcode;
    }
    if (s->partial.size() + size > opt.max_message_bytes) {
      log("session " + std::to_string(s->number) + ": a message over " +
          std::to_string(opt.max_message_bytes) + " bytes: closed");
      const std::string payload = "\x03\xf1message too big";  // 1009
      mg_websocket_write(c, MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE, payload.data(), payload.size());
      return 0;
    }
    s->partial.append(data, size);
    if (!fin) return 1;
    const std::string text = std::exchange(s->partial, {});
    heard(*s);
    {
      std::lock_guard lock(mutex);
      ++stats.messages;
    }
    if (s->partial_opcode != MG_WEBSOCKET_OPCODE_TEXT) {
      bad(*s, nullptr, "a binary frame is no message: send JSON text");
      return 1;
    }
    // To the station's own thread: civetweb's threads have small stacks, and a request may run
    // deep (peg start loads a Lua policy); a slow one holds up no socket.
    {
      std::lock_guard lock(inbox_mutex);
      if (inbox_bytes + text.size() > opt.max_queued_bytes) {
        bad(*s, nullptr,
            "the station is busy: " + std::to_string(inbox_bytes) +
                " bytes of messages wait; this one was dropped");
        return 1;
      }
      inbox_bytes += text.size();
      inbox.push_back({s, text});
    }
    inbox_changed.notify_one();
    return 1;
  }

  // The messages of every page, in the order they came.
  void dispatch_loop() {
    std::unique_lock lock(inbox_mutex);
    for (;;) {
      inbox_changed.wait(lock, [&] { return inbox_stopping || !inbox.empty(); });
      if (inbox_stopping) return;
      Inbound in = std::move(inbox.front());
      inbox.pop_front();
      inbox_bytes -= in.text.size();
      lock.unlock();
      if (const std::shared_ptr<Session> s = in.session.lock()) {
        try {
          on_message(s, in.text);
        } catch (const std::exception& e) {
          s->push(text_of(error_reply(nullptr, std::string("internal error: ") + e.what())));
        }
      }
      lock.lock();
    }
  }

  void heard(Session& s) {
    s.heard_s = steady_now();
    server.heard_from(s.party);
  }

  void bad(Session& s, const json& id, const std::string& why) {
    {
      std::lock_guard lock(mutex);
      ++stats.bad_messages;
    }
    s.push(text_of(error_reply(id, why)));
  }

  void on_message(const std::shared_ptr<Session>& s, const std::string& text) {
    const Message m = read_message(text);
    if (!m.error.empty()) return bad(*s, m.id, m.error);
    const json& b = m.body;
    const std::string vehicle = b.value("vehicle", std::string());
    switch (m.type) {
      case MessageType::kPing:
        s->push(
            text_of({{"type", "pong"}, {"id", m.id}, {"t", b.contains("t") ? b["t"] : json()}}));
        return;
      case MessageType::kLine: {
        const std::string line = b["text"];
        const console::ParsedLine p = parse_page_line(line, vehicle);
        if (!p.error.empty() || !p.command)
          return s->push(text_of(error_reply(m.id, p.error.empty() ? "not a command" : p.error))),
                 void();
        if (p.request.is_null()) {
          std::vector<std::string> names;
          {
            std::lock_guard lock(mutex);
            names = vehicles;
          }
          s->push(text_of(reply_json(m.id, console_own(p, line, names))));
          return;
        }
        return submit(s, m.id, p);
      }
      case MessageType::kLoad: {
        std::string bytes;
        if (b.contains("hex")) {
          const Result<std::string> decoded = from_hex(b["hex"]);
          if (!decoded) return bad(*s, m.id, decoded.error().text());
          bytes = *decoded;
        } else {
          bytes = b["text"];
        }
        const console::ParsedLine p = parse_dropped_file(b["name"], bytes, vehicle);
        if (!p.error.empty() || p.request.is_null()) return bad(*s, m.id, p.error);
        return submit(s, m.id, p);
      }
    }
  }

  // A request of the command table: to the command authority (take, release), refused to a
  // viewer when it needs authority, else to the service; its reply to the page.
  void submit(const std::shared_ptr<Session>& s, const json& id, const console::ParsedLine& p) {
    const std::string op = p.request.value("op", std::string());
    if (p.command->door == console::Door::kLink) {
      const std::string said = op == "take" ? server.take(s->party) : server.release(s->party);
      const json answer = {{"ok", true},
                           {"text", said},
                           {"you_command", server.commands(s->party)},
                           {"commander", server.commander()}};
      s->push(text_of(reply_json(id, answer)));
      return;
    }
    if (console::needs_authority(op) && !server.commands(s->party)) {
      s->push(text_of(error_reply(id, viewer_refusal(op, server.commander()))));
      return;
    }
    std::weak_ptr<Session> to = s;
    service.handle(p.request, [to, id](json reply) {
      if (const std::shared_ptr<Session> page = to.lock())
        page->push(text_of(reply_json(id, std::move(reply))));
    });
  }

  void ws_close(const mg_connection* c) {
    std::shared_ptr<Session> s;
    {
      std::lock_guard lock(mutex);
      const auto it = sessions.find(c);
      if (it == sessions.end()) return;
      s = it->second;
      sessions.erase(it);
    }
    s->end();
    server.close_party(s->party);
    log("session " + std::to_string(s->number) + " closed (" + s->peer + ")");
  }

  // The link server's telemetry (events, authority, failsafes), on its thread: to every page.
  void on_event(const json& telemetry) {
    json e = telemetry;
    e["type"] = "event";
    const std::string text = text_of(e);
    std::vector<std::shared_ptr<Session>> all;
    {
      std::lock_guard lock(mutex);
      for (const auto& [c, s] : sessions) all.push_back(s);
    }
    for (const auto& s : all) s->push(text);
  }

  // Ten times a second: the service's snapshot, who commands, the game; each page's own part
  // (you_command, link) spliced in front of the shared body, dumped once.
  void tick_loop() {
    auto next = std::chrono::steady_clock::now();
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(opt.status_period_s));
    std::unique_lock lock(tick_mutex);
    while (!stopping) {
      tick.wait_until(lock, next, [&] { return stopping; });
      if (stopping) return;
      next += period;
      if (next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now() + period;
      lock.unlock();
      send_status();
      lock.lock();
    }
  }

  void send_status() {
    std::vector<std::shared_ptr<Session>> all;
    {
      std::lock_guard lock(mutex);
      for (const auto& [c, s] : sessions) all.push_back(s);
    }
    json status = service.snapshot();
    std::vector<std::string> names;
    if (status.contains("vehicles") && status["vehicles"].is_array())
      for (const json& v : status["vehicles"]) names.push_back(v.value("vehicle", std::string()));
    {
      std::lock_guard lock(mutex);
      vehicles = std::move(names);
    }
    if (all.empty()) return;
    status["type"] = "status";
    status["commander"] = server.commander();
    status["game"] = opt.game ? opt.game() : json();
    const std::string body = text_of(status);
    const double now = steady_now();
    std::uint64_t skipped = 0;
    for (const auto& s : all) {
      if (now - s->heard_s.load() > opt.idle_timeout_s) {
        s->close("silent for more than " + std::to_string(static_cast<int>(opt.idle_timeout_s)) +
                 " s (a page pings every second)");
        continue;
      }
      char own[96];
      std::snprintf(own, sizeof own, "{\"you_command\":%s,\"link\":{\"age_s\":%.3f},",
                    server.commands(s->party) ? "true" : "false", now - s->heard_s.load());
      skipped += s->set_status(own + body.substr(1));
    }
    std::lock_guard lock(mutex);
    stats.status_frames += all.size();
    stats.status_skipped += skipped;
  }

  // f(), or `failed` if it threw (logged).
  template <class F>
  int guarded(const char* what, int failed, F&& f) {
    try {
      return f();
    } catch (const std::exception& e) {
      log(std::string("internal error in ") + what + ": " + e.what());
      return failed;
    }
  }

  void start() {
    static const unsigned kLibrary = mg_init_library(0);  // once a process, never undone
    (void)kLibrary;
    const std::string ports = opt.bind + ":" + std::to_string(opt.port);
    const std::string threads = std::to_string(opt.max_sessions + 8);
    const char* options[] = {"listening_ports",
                             ports.c_str(),
                             "num_threads",
                             threads.c_str(),
                             "request_timeout_ms",
                             "10000",
                             "websocket_timeout_ms",
                             "30000",
                             "enable_directory_listing",
                             "no",
                             nullptr};
    mg_callbacks callbacks{};
    callbacks.log_message = [](const mg_connection* c, const char* message) {
      auto* self = static_cast<Impl*>(mg_get_user_data(mg_get_context(c)));
      if (self) self->log_refusal(std::string("civetweb: ") + message);
      return 1;
    };
    mg_init_data init{};
    init.callbacks = &callbacks;
    init.user_data = this;
    init.configuration_options = options;
    mg_error_data error{};
    unsigned code = 0;
    char why[256] = {};
    error.code = &code;
    error.text = why;
    error.text_buffer_size = sizeof why;
    ctx = mg_start2(&init, &error);
    if (!ctx)
      throw std::runtime_error("station: cannot listen on " + ports + (*why ? ": " : "") + why);
    mg_server_port bound[4];
    const int n = mg_get_server_ports(ctx, 4, bound);
    port = n > 0 ? static_cast<std::uint16_t>(bound[0].port) : 0;
    // No exception may cross into civetweb's C: each handler logs it and ends that connection.
    mg_set_request_handler(
        ctx, "/",
        [](mg_connection* c, void* self) {
          auto* me = static_cast<Impl*>(self);
          return me->guarded("a request", 500, [&] { return me->request(c); });
        },
        this);
    mg_set_websocket_handler(
        ctx, "/ws",
        [](const mg_connection* c, void* self) {
          auto* me = static_cast<Impl*>(self);
          return me->guarded("an upgrade", 1, [&] { return me->ws_connect(c); });
        },
        [](mg_connection* c, void* self) {
          auto* me = static_cast<Impl*>(self);
          me->guarded("a new session", 0, [&] { return me->ws_ready(c), 0; });
        },
        [](mg_connection* c, int bits, char* data, std::size_t size, void* self) {
          auto* me = static_cast<Impl*>(self);
          return me->guarded("a message", 0, [&] { return me->ws_data(c, bits, data, size); });
        },
        [](const mg_connection* c, void* self) {
          auto* me = static_cast<Impl*>(self);
          me->guarded("a closing session", 0, [&] { return me->ws_close(c), 0; });
        },
        this);
    {
      std::lock_guard lock(feed->mutex);
      feed->station = this;
    }
    server.add_listener([feed = feed](const json& telemetry) {
      std::lock_guard lock(feed->mutex);
      if (feed->station) feed->station->on_event(telemetry);
    });
    ticker = std::thread([this] { tick_loop(); });
    dispatcher = std::thread([this] { dispatch_loop(); });
  }

  void stop() {
    if (!ctx) return;
    {
      std::lock_guard lock(tick_mutex);
      stopping = true;
    }
    tick.notify_all();
    if (ticker.joinable()) ticker.join();
    {
      std::lock_guard lock(feed->mutex);
      feed->station = nullptr;
    }
    {
      std::lock_guard lock(inbox_mutex);
      inbox_stopping = true;
      inbox.clear();
    }
    inbox_changed.notify_all();
    if (dispatcher.joinable()) dispatcher.join();
    mg_stop(ctx);  // closes every WebSocket (their close handlers run) and joins civetweb's threads
    ctx = nullptr;
    std::map<const mg_connection*, std::shared_ptr<Session>> left;
    {
      std::lock_guard lock(mutex);
      left.swap(sessions);
    }
    for (auto& [c, s] : left) {
      s->end();
      server.close_party(s->party);
    }
  }
};

Station::Station(link::Service& service, link::Server& server, StationOptions options)
    : impl_(std::make_unique<Impl>(service, server, std::move(options))) {
  impl_->start();
}

Station::~Station() {
  stop();
}

std::uint16_t Station::port() const {
  return impl_->port;
}

std::string Station::login_url() const {
  return "http://" + impl_->opt.bind + ":" + std::to_string(impl_->port) +
         "/?token=" + impl_->token;
}

void Station::stop() {
  impl_->stop();
}

StationStats Station::stats() const {
  std::lock_guard lock(impl_->mutex);
  StationStats s = impl_->stats;
  s.open = impl_->sessions.size();
  return s;
}

}  // namespace fms::station
