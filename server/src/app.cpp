#include "app.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <random>

#include "haptics/check.h"
#include "problem.h"

namespace haptics::server {

namespace {

RtOptions LoopOptions(const ServerConfig& c) {
  RtOptions o;
  o.tick_ns = c.realtime.tick_us * 1000LL;
  o.catchup_ticks = c.realtime.catchup_ticks;
  o.workers = c.realtime.workers;
  o.sched_fifo = c.realtime.sched_fifo;
  o.priority = c.realtime.priority;
  o.lock_memory = c.realtime.lock_memory;
  o.keep_cpus_awake = c.realtime.keep_cpus_awake;
  o.command_queue = static_cast<std::size_t>(c.realtime.command_queue);
  o.tick_budget = c.realtime.tick_budget;
  o.max_slots = static_cast<std::size_t>(c.limits.max_experiments) + 1;
  return o;
}

// 128 random bits as hex, from the system's entropy source.
std::string GenerateToken() {
  std::random_device rd;
  std::string out;
  for (int i = 0; i < 4; ++i) {
    char buf[9];
    std::snprintf(buf, sizeof buf, "%08x", static_cast<unsigned>(rd()));
    out += buf;
  }
  return out;
}

ServerConfig WithToken(ServerConfig c) {
  if (c.token == "auto") c.token = GenerateToken();
  return c;
}

RouterOptions MakeRouterOptions(const ServerConfig& c) {
  RouterOptions o;
  o.token = c.token;
  o.site.hosts = SiteHosts(c);
  o.site.origins = c.allowed_origins;
  o.site.port = static_cast<unsigned>(c.port);
  o.body_bytes = c.limits.body_bytes;
  o.upload_bytes = c.limits.upload_bytes;
  return o;
}

}  // namespace

App::App(ServerConfig config)
    : token_generated_(config.token == "auto"),
      config_(WithToken(std::move(config))),
      rt_(std::make_unique<RtLoop>(LoopOptions(config_))),
      experiments_(config_, *rt_),
      jobs_(config_.limits.max_jobs, config_.limits.max_jobs, config_.limits.kept_jobs),
      publisher_(experiments_, config_, foxglove_),
      router_(MakeRouterOptions(config_)),
      services_{config_, experiments_, jobs_, *rt_, counters_, router_, MonotonicNs()} {
  AddInfoRoutes(router_, services_);
  AddExperimentRoutes(router_, services_);
  AddModelRoutes(router_, services_);
  AddJobRoutes(router_, services_);
  AddSweepRoutes(router_, services_);
  AddReproduceRoutes(router_, services_);
  experiments_.Create(CreateRequest{.id = "default"});
}

App::~App() { Shutdown(); }

void App::Start() {
  if (started_) return;
  started_ = true;
  rt_->Start();
  if (config_.realtime.sched_fifo && !rt_->sched_fifo_granted()) {
    spdlog::warn("real-time thread: SCHED_FIFO refused (needs CAP_SYS_NICE or rtprio limit); running with normal priority");
  }
  if (config_.realtime.keep_cpus_awake && rt_->cpus_kept_awake() == 0) {
    spdlog::warn("real-time thread: keep_cpus_awake refused (pinning or SCHED_IDLE failed); cores may halt between ticks");
  }
  if (config_.realtime.lock_memory && !rt_->memory_locked()) {
    spdlog::warn("real-time thread: mlockall refused or skipped (RLIMIT_MEMLOCK too small); memory may page");
  }
  publisher_.Start();
  jobs_.Start();
}

void App::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  if (started_) {
    rt_->Stop();
    publisher_.Stop();
    publisher_.PublishOnce(MonotonicNs());  // the last records still in the rings
  }
  publisher_.CloseFiles();  // the recordings on disk get their last rows
  jobs_.Shutdown();
  experiments_.CloseAllStreams();
  foxglove_.CloseAll();
}

ws_protocol::Grant App::OpenStream(const HttpRequest& req) {
  ws_protocol::Grant g = ws_protocol::CheckUpgrade(req, router_.options());
  if (!experiments_.Exists(g.experiment)) {
    throw HttpError(404, "not-found", "no experiment \"" + g.experiment + "\"", "id");
  }
  return g;
}

FoxgloveGrant App::OpenFoxglove(const HttpRequest& req, std::string_view subprotocols) {
  try {
    return CheckFoxgloveUpgrade(req, subprotocols, router_.options(), config_.telemetry);
  } catch (const ParamError& e) {
    throw HttpError(400, "validation", e.what(), e.path());
  }
}

bool App::Subscribe(const std::string& id, const std::shared_ptr<Subscriber>& sub) {
  const Limits& L = config_.limits;
  sub->sample_hz = config_.telemetry.sample_hz;
  sub->frame_hz = config_.telemetry.frame_hz;
  sub->queue_frames = L.ws_queue_frames;
  sub->queue_bytes = L.ws_queue_bytes;
  sub->frame_rows = L.ws_frame_rows;
  sub->rows_per_s = L.ws_rows_per_s;
  sub->subscription_changes = RateBudget(L.ws_subscriptions_per_s);
  sub->next_frame_ns = MonotonicNs();
  if (!experiments_.Subscribe(id, sub)) return false;
  counters_.ws_clients += 1;
  return true;
}

void App::Unsubscribe(const std::string& id, const Subscriber* sub) {
  counters_.ws_clients -= 1;
  experiments_.Unsubscribe(id, sub);
}

std::string App::OnClientMessage(const std::string& id, Subscriber& sub, bool may_operate, std::string_view text) {
  const ws_protocol::Rates current{sub.sample_hz.load(), sub.frame_hz.load()};
  const ws_protocol::Outcome o = ws_protocol::HandleClientMessage(text, may_operate, current, sub.subscription_changes, MonotonicNs());
  if (o.subscribe) {
    sub.sample_hz = o.subscribe->sample_hz;
    sub.frame_hz = o.subscribe->frame_hz;
  }
  if (o.live_force && !experiments_.SetLiveForce(id, *o.live_force)) {
    return ws_protocol::ErrorFrame(503, "the real-time command queue is full, or the experiment is gone", "f_h");
  }
  return o.reply;
}

}  // namespace haptics::server
