#include "server_config.h"

#include <boost/asio/ip/address.hpp>
#include <cctype>

#include "haptics/check.h"
#include "haptics/json_reader.h"

namespace haptics::server {

using nlohmann::json;

namespace {

std::vector<std::string> Strings(ObjectReader& r, std::string_view key) {
  std::vector<std::string> out;
  const json* a = r.Array(key);
  if (!a) return out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    if (!(*a)[i].is_string()) throw ParamError(AtIndex(r.At(key), i), "expected a string, got " + TypeName((*a)[i]));
    out.push_back((*a)[i].get<std::string>());
  }
  return out;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

ServerConfig LoadServerConfig(const json& j) {
  ServerConfig c;
  ObjectReader r(j, "");
  r.String("bind", c.bind);
  r.Integer("port", c.port, 0, 65535);
  r.String("web_root", c.web_root);
  r.String("token", c.token);
  if (r.Has("allowed_hosts")) c.allowed_hosts = Strings(r, "allowed_hosts");
  if (r.Has("allowed_origins")) c.allowed_origins = Strings(r, "allowed_origins");
  {
    ObjectReader l(r.Object("limits"), "limits");
    Limits& L = c.limits;
    l.Integer("max_experiments", L.max_experiments, 1, 1000);
    l.Integer("body_bytes", L.body_bytes, 1024, std::size_t{1} << 30);
    l.Integer("upload_bytes", L.upload_bytes, 1024, std::size_t{1} << 30);
    l.Integer("header_bytes", L.header_bytes, 1024, std::size_t{1} << 20);
    l.Integer("connections", L.connections, 1, 100000);
    l.Integer("connections_per_client", L.connections_per_client, 1, 100000);
    l.Number("header_timeout_s", L.header_timeout_s, 0.1, 3600);
    l.Number("read_timeout_s", L.read_timeout_s, 0.1, 3600);
    l.Integer("ws_message_bytes", L.ws_message_bytes, 64, std::size_t{1} << 20);
    l.Integer("ws_queue_frames", L.ws_queue_frames, 2, 100000);
    l.Integer("ws_queue_bytes", L.ws_queue_bytes, 65536, std::size_t{1} << 30);
    l.Integer("ws_frame_rows", L.ws_frame_rows, 1, 100000);
    l.Number("ws_rows_per_s", L.ws_rows_per_s, 1, 1e7);
    l.Number("ws_idle_timeout_s", L.ws_idle_timeout_s, 0.5, 3600);
    l.Number("ws_unused_timeout_s", L.ws_unused_timeout_s, 0.5, 86400);
    l.Number("ws_subscriptions_per_s", L.ws_subscriptions_per_s, 1, 1e6);
    l.Integer("max_jobs", L.max_jobs, 1, 64);
    l.Integer("kept_jobs", L.kept_jobs, 1, 100000);
    l.RejectUnknown();
  }
  {
    ObjectReader rt(r.Object("realtime"), "realtime");
    RealtimeSettings& R = c.realtime;
    rt.Integer("workers", R.workers, 0, 64);
    rt.Integer("tick_us", R.tick_us, 100, 100000);
    rt.Integer("catchup_ticks", R.catchup_ticks, 1, 10000);
    rt.Bool("sched_fifo", R.sched_fifo);
    rt.Integer("priority", R.priority, 1, 99);
    rt.Bool("lock_memory", R.lock_memory);
    rt.Bool("keep_cpus_awake", R.keep_cpus_awake);
    rt.Integer("ring_records", R.ring_records, 64, 1 << 24);
    rt.Integer("command_queue", R.command_queue, 16, 1 << 20);
    rt.Number("tick_budget", R.tick_budget, 0.05, 0.95);
    rt.Number("max_load", R.max_load, 0.0, 0.95);
    rt.RejectUnknown();
  }
  {
    ObjectReader t(r.Object("telemetry"), "telemetry");
    t.Number("sample_hz", c.telemetry.sample_hz, 0.1, 1e6);
    t.Number("frame_hz", c.telemetry.frame_hz, 0.1, 1000);
    t.Number("status_hz", c.telemetry.status_hz, 0.01, 100);
    t.RejectUnknown();
  }
  {
    ObjectReader rec(r.Object("recording"), "recording");
    rec.Bool("enabled", c.recording.enabled);
    rec.Number("sample_hz", c.recording.sample_hz, 0.1, 1e6);
    rec.Integer("max_rows", c.recording.max_rows, 1LL, 100'000'000LL);
    rec.String("dir", c.recording.dir);
    rec.RejectUnknown();
  }
  r.RejectUnknown();
  if (c.realtime.max_load > c.realtime.tick_budget) {
    throw ParamError("realtime.max_load", "must not exceed realtime.tick_budget (" + FormatNumber(c.realtime.tick_budget) + ")");
  }
  boost::system::error_code ec;
  boost::asio::ip::make_address(c.bind, ec);
  if (ec) throw ParamError("bind", "\"" + c.bind + "\" is not an IP address");
  return c;
}

std::vector<std::string> SiteHosts(const ServerConfig& c) {
  std::vector<std::string> hosts;
  for (const auto& h : c.allowed_hosts) hosts.push_back(Lower(h));
  const auto addr = boost::asio::ip::make_address(c.bind);
  std::string self = Lower(addr.to_string());
  if (addr.is_v6()) self.insert(self.begin(), '['), self.push_back(']');
  hosts.push_back(std::move(self));
  if (addr.is_loopback() || addr.is_unspecified()) {  // reachable as localhost too
    for (const char* h : {"127.0.0.1", "localhost", "[::1]"}) hosts.emplace_back(h);
  }
  return hosts;
}

}  // namespace haptics::server
