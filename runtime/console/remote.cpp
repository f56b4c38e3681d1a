// The console's backend over the authenticated link (docs/link.md): the same requests, sent to
// `fms serve`.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "console/console.h"
#include "link/client.h"
#include "link/key.h"

namespace fms::console {

namespace {

class RemoteBackend : public Backend {
 public:
  RemoteBackend(link::ClientOptions options, std::string where) : where_(std::move(where)) {
    options.on_telemetry = [this](const nlohmann::json& j) {
      std::lock_guard lock(mutex_);
      if (handler_) handler_(j);
    };
    client_ = std::make_unique<link::Client>(std::move(options));
  }
  ~RemoteBackend() override { RemoteBackend::close(); }

  nlohmann::json call(const nlohmann::json& request) override {
    try {
      return client_->call(request, reply_timeout_s(request.value("op", std::string())));
    } catch (const link::LinkError& e) {
      return {{"ok", false}, {"error", e.what()}};
    }
  }
  // The link client's call blocks, so a cancellable one runs on a thread of its own; given
  // up, that thread ends when the reply comes or the link closes (close() joins it).
  nlohmann::json call_cancellable(const nlohmann::json& request,
                                  const std::function<bool()>& cancelled) override {
    auto pending = std::make_shared<Pending>();
    {
      // SIGINT stays with the console's thread.
      sigset_t only, previous;
      sigemptyset(&only);
      sigaddset(&only, SIGINT);
      pthread_sigmask(SIG_BLOCK, &only, &previous);
      std::lock_guard lock(callers_mutex_);
      // Those answered since are joined here, so given-up calls do not pile up.
      std::erase_if(callers_, [](Caller& c) {
        if (!c.pending->finished.load()) return false;
        c.thread.join();
        return true;
      });
      std::thread caller([this, request, pending] {
        nlohmann::json r = call(request);
        std::lock_guard done_lock(pending->mutex);
        pending->reply = std::move(r);
        pending->finished = true;
        pending->done.notify_all();
      });
      callers_.push_back({pending, std::move(caller)});
      pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    }
    std::unique_lock lock(pending->mutex);
    while (!pending->reply) {
      if (cancelled()) return {{"ok", false}, {"cancelled", true}, {"error", "cancelled"}};
      pending->done.wait_for(lock, std::chrono::milliseconds(50));
    }
    return *pending->reply;
  }
  std::string quit_effect() const override {
    if (!client_ || !client_->commander()) return {};
    return "releases command: they fly on with what they are flying, no console commanding them "
           "and no failsafe (a vehicle done with its mission hovers until a console takes "
           "command)";
  }
  void set_telemetry(std::function<void(const nlohmann::json&)> handler) override {
    std::lock_guard lock(mutex_);
    handler_ = std::move(handler);
  }
  std::string where() const override { return where_; }
  void close() override {
    if (client_) client_->close(/*release=*/true);
    std::lock_guard lock(callers_mutex_);
    for (Caller& c : callers_)
      if (c.thread.joinable()) c.thread.join();
    callers_.clear();
  }
  const link::Client& client() const { return *client_; }

 private:
  std::string where_;
  std::mutex mutex_;
  std::function<void(const nlohmann::json&)> handler_;
  std::unique_ptr<link::Client> client_;
  struct Pending {
    std::mutex mutex;
    std::condition_variable done;
    std::optional<nlohmann::json> reply;
    std::atomic<bool> finished{false};
  };
  struct Caller {
    std::shared_ptr<Pending> pending;
    std::thread thread;
  };
  std::mutex callers_mutex_;
  std::vector<Caller> callers_;  // the cancellable calls' threads
};

}  // namespace

std::unique_ptr<Backend> connect(const LinkArgs& args, bool command) {
  if (args.host.empty() || !args.port) throw std::runtime_error("no server given (HOST:PORT)");
  link::ClientOptions o;
  o.host = args.host;
  o.port = *args.port;
  o.key = link::load_key(args.key_file);
  o.command = command;
  return std::make_unique<RemoteBackend>(std::move(o), args.host + ":" + std::to_string(o.port));
}

}  // namespace fms::console
