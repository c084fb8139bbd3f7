// The application: experiments, jobs, the publisher thread and the HTTP routes.
//
// Route handlers are functions from request to response (App::Handle), testable
// without sockets. The route table is the single source of both the router and the
// OpenAPI document (/api/v1/openapi.json).
//
// Threads: HTTP handlers run on the I/O thread and take `mu_`; the publisher thread
// drains each experiment's telemetry ring, decimates, records and broadcasts; the
// real-time thread (rt_loop.h) only sees commands. Memorize jobs run in worker threads.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "rt_loop.h"
#include "server_config.h"

namespace haptics::server {

struct HttpRequest {
  std::string method;         //!< "GET", "POST", ...
  std::string target;         //!< path and query, as received
  std::string body;
  std::string authorization;  //!< Authorization header
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
};

//! An RFC 9457 problem+json response; `field` names the offending value.
HttpResponse Problem(int status, const std::string& slug, const std::string& detail, const std::string& field = "");

//! A WebSocket client of one experiment's stream. `send` and `close` are called from
//! the publisher or control threads and must only post to the client's I/O thread.
struct Subscriber {
  //! Hands one frame to the client's queue (telemetry frames carry their row count).
  std::function<void(std::shared_ptr<const std::string> frame, bool telemetry, int rows)> send;
  std::function<void()> close;
  std::atomic<double> sample_hz{1000};  //!< rows per simulated second [Hz]
  std::atomic<double> frame_hz{30};     //!< frames per wall-clock second [Hz]
  std::atomic<int> posted{0};           //!< frames handed over but not yet queued by the session
  std::atomic<long long> dropped_frames{0}, dropped_rows{0}, sent_frames{0};
  int queue_limit = 32;
  // Publisher-only state.
  std::string rows;
  int row_count = 0;
  double next_sample_t = 0;
  std::int64_t next_frame_ns = 0, next_status_ns = 0, first_ns = 0, last_ns = 0;
  long long seq = 0;
};

class App {
 public:
  explicit App(ServerConfig config);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  //! Starts the real-time and publisher threads.
  void Start();
  //! Stops the real-time thread, drains telemetry into the recordings, writes them to
  //! the recording directory and closes every stream. Idempotent.
  void Shutdown();

  //! Every HTTP route except the WebSocket upgrade.
  HttpResponse Handle(const HttpRequest& req);

  //! WebSocket upgrade check for `target`: empty optional if the stream may open
  //! (then `id` is the experiment), else the refusal. `may_operate` says whether the
  //! client may send operator input (token check).
  std::optional<HttpResponse> CheckStream(const HttpRequest& req, const std::string& origin, const std::string& host,
                                          std::string& id, bool& may_operate);
  bool Subscribe(const std::string& id, const std::shared_ptr<Subscriber>& sub);
  void Unsubscribe(const std::string& id, const Subscriber* sub);
  //! A client's text message; returns a reply frame or "" (operator, subscribe).
  std::string OnClientMessage(const std::string& id, Subscriber& sub, bool may_operate, const std::string& text);

  //! Body limit for a request line (uploads get the larger one).
  std::size_t BodyLimit(const std::string& method, const std::string& target) const;
  //! Counts a response status for /metrics.
  void CountStatus(int status);
  void AddConnection(int delta) { connections_ += delta; }
  int connections() const { return connections_.load(); }

  const ServerConfig& config() const { return config_; }
  //! The OpenAPI 3.1 document built from the route table.
  nlohmann::json OpenApi() const;
  //! "GET /api/v1/health", ... for every route in the table.
  std::vector<std::string> RouteList() const;
  const RtLoop& rt() const { return *rt_; }

  struct Route;
  struct Entry;
  struct Job;
  struct Ctx;

 private:
  void PublisherLoop();
  void PublishOnce(std::int64_t now);
  void DrainReturnedLocked();
  bool PushLocked(const Command& c);
  void FlushRecordings();

  std::shared_ptr<Entry> CreateEntryLocked(const std::string& id, const nlohmann::json& body);
  nlohmann::json ViewLocked(const Entry& e) const;
  nlohmann::json StatusJson(const Entry& e) const;
  std::string MetricsText();

  ServerConfig config_;
  std::unique_ptr<RtLoop> rt_;
  std::vector<Route> routes_;

  mutable std::mutex mu_;  //!< entries, jobs, commands (one logical producer)
  std::map<std::string, std::shared_ptr<Entry>> entries_;
  std::map<Slot*, std::shared_ptr<Slot>> retiring_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  long long next_experiment_ = 1, next_job_ = 1;

  std::mutex status_mu_;
  std::map<int, long long> status_counts_;
  std::atomic<int> connections_{0};
  std::atomic<long long> ws_clients_{0};

  std::thread publisher_;
  std::atomic<bool> stop_publisher_{false};
  bool started_ = false, shut_down_ = false;
  std::int64_t start_ns_ = 0;

  friend struct Routes;
};

}  // namespace haptics::server
