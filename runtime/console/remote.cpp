// The console's backend over the authenticated link (docs/link.md): the same requests, sent to
// `fms serve`.
#include <stdexcept>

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
  void set_telemetry(std::function<void(const nlohmann::json&)> handler) override {
    std::lock_guard lock(mutex_);
    handler_ = std::move(handler);
  }
  std::string where() const override { return where_; }
  void close() override {
    if (client_) client_->close(/*release=*/true);
  }
  const link::Client& client() const { return *client_; }

 private:
  std::string where_;
  std::mutex mutex_;
  std::function<void(const nlohmann::json&)> handler_;
  std::unique_ptr<link::Client> client_;
};

}  // namespace

double reply_timeout_s(const std::string& op) {
  return op == "wait" || op == "peg_wait" ? 24 * 3600.0 : 60.0;
}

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
