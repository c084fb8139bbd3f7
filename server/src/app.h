// The application's lifecycle: it owns the real-time loop, the experiment registry,
// the job pool, the publisher and the router, starts them in order and stops them in
// reverse, writing every recording on the way out.
//
// Threads: the real-time thread (rt_loop.h) steps experiments; the publisher thread
// (publisher.h) drains, records and broadcasts; job workers (jobs.h) memorize and sweep; the I/O
// thread (net.h) runs sessions and calls Handle and the stream functions below.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "experiments.h"
#include "foxglove_backend.h"
#include "foxglove_hub.h"
#include "handlers.h"
#include "http_message.h"
#include "jobs.h"
#include "publisher.h"
#include "router.h"
#include "rt_loop.h"
#include "server_config.h"
#include "status.h"
#include "ws_protocol.h"

namespace haptics::server {

class App {
 public:
  explicit App(ServerConfig config);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  //! Starts the real-time loop, the publisher and the job workers.
  void Start();
  //! Stops the loop, drains telemetry into the recordings and their files (closed then),
  //! joins the jobs and closes every stream. Idempotent.
  void Shutdown();

  //! Every HTTP route except the WebSocket upgrade (pure: Router::Handle).
  HttpResponse Handle(const HttpRequest& req) const { return router_.Handle(req); }
  const Router& router() const { return router_; }
  //! The listener tells the port it bound (for the Host and Origin checks).
  void SetListeningPort(unsigned port) { router_.SetPort(port); }

  //! The WebSocket upgrade of `req`: a grant, or throws HttpError (the refusal).
  ws_protocol::Grant OpenStream(const HttpRequest& req);
  //! Registers a stream client with the server's default rates and limits.
  bool Subscribe(const std::string& id, const std::shared_ptr<Subscriber>& sub);
  void Unsubscribe(const std::string& id, const Subscriber* sub);
  //! A client's text message; returns the reply frame or "".
  std::string OnClientMessage(const std::string& id, Subscriber& sub, bool may_operate, std::string_view text);

  //! The Foxglove upgrade of `req` offering `subprotocols`: a grant, or throws HttpError.
  FoxgloveGrant OpenFoxglove(const HttpRequest& req, std::string_view subprotocols);
  FoxgloveHub& foxglove() { return foxglove_; }
  Experiments& experiments() { return experiments_; }

  ServerCounters& counters() { return counters_; }
  //! The token mutating requests need ("" = none); generated when configured "auto".
  const std::string& token() const { return config_.token; }
  bool token_generated() const { return token_generated_; }
  const ServerConfig& config() const { return config_; }
  const RtLoop& rt() const { return *rt_; }
  Jobs& jobs() { return jobs_; }

 private:
  bool token_generated_;
  ServerConfig config_;
  std::unique_ptr<RtLoop> rt_;
  ServerCounters counters_;
  Experiments experiments_;
  FoxgloveHub foxglove_;
  Jobs jobs_;
  Publisher publisher_;
  Router router_;
  Services services_;
  bool started_ = false, shut_down_ = false;
};

}  // namespace haptics::server
