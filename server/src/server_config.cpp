#include "server_config.h"

#include <set>

#include "haptics/check.h"

namespace haptics::server {
namespace {

using nlohmann::json;

// Strict object reader: every key optional, unknown keys rejected, errors name the path.
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) throw ParamError(path_.empty() ? "(root)" : path_, "expected an object");
  }
  const json* Get(const std::string& key) {
    known_.insert(key);
    return j_.contains(key) ? &j_.at(key) : nullptr;
  }
  std::string At(const std::string& key) const { return JoinPath(path_, key); }
  void Number(const std::string& key, double& out, double lo, double hi) {
    if (const json* v = Get(key)) {
      if (!v->is_number()) throw ParamError(At(key), "expected a number");
      out = v->get<double>();
      CheckRange(At(key), out, lo, hi);
    }
  }
  template <class Int>
  void Integer(const std::string& key, Int& out, long long lo, long long hi) {
    if (const json* v = Get(key)) {
      if (!v->is_number_integer()) throw ParamError(At(key), "expected an integer");
      CheckCount(At(key), v->get<long long>(), lo, hi);
      out = static_cast<Int>(v->get<long long>());
    }
  }
  void Bool(const std::string& key, bool& out) {
    if (const json* v = Get(key)) {
      if (!v->is_boolean()) throw ParamError(At(key), "expected true or false");
      out = v->get<bool>();
    }
  }
  void String(const std::string& key, std::string& out) {
    if (const json* v = Get(key)) {
      if (!v->is_string()) throw ParamError(At(key), "expected a string");
      out = v->get<std::string>();
    }
  }
  const json& Object(const std::string& key) {
    static const json empty = json::object();
    const json* v = Get(key);
    return v ? *v : empty;
  }
  void Done() const {
    for (const auto& [k, v] : j_.items()) {
      if (!known_.count(k)) throw ParamError(At(k), "unknown key");
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> known_;
};

}  // namespace

ServerConfig LoadServerConfig(const json& j) {
  ServerConfig c;
  c.allowed_origins = {"http://127.0.0.1:8080", "http://localhost:8080"};
  Reader r(j, "");
  r.String("bind", c.bind);
  r.Integer("port", c.port, 0, 65535);
  r.String("web_root", c.web_root);
  r.String("token", c.token);
  if (const json* o = r.Get("allowed_origins")) {
    if (!o->is_array()) throw ParamError("allowed_origins", "expected an array of strings");
    c.allowed_origins.clear();
    for (const auto& s : *o) {
      if (!s.is_string()) throw ParamError("allowed_origins", "expected an array of strings");
      c.allowed_origins.push_back(s.get<std::string>());
    }
  }
  {
    Reader l(r.Object("limits"), "limits");
    Limits& L = c.limits;
    l.Integer("max_experiments", L.max_experiments, 1, 1000);
    l.Integer("body_bytes", L.body_bytes, 1024, 1LL << 30);
    l.Integer("upload_bytes", L.upload_bytes, 1024, 1LL << 30);
    l.Integer("header_bytes", L.header_bytes, 1024, 1 << 20);
    l.Integer("connections", L.connections, 1, 100000);
    l.Number("read_timeout_s", L.read_timeout_s, 0.1, 3600);
    l.Integer("ws_message_bytes", L.ws_message_bytes, 64, 1 << 20);
    l.Integer("ws_queue_frames", L.ws_queue_frames, 2, 100000);
    l.Number("ws_idle_timeout_s", L.ws_idle_timeout_s, 0.5, 3600);
    l.Integer("max_jobs", L.max_jobs, 1, 64);
    l.Done();
  }
  {
    Reader rt(r.Object("realtime"), "realtime");
    RealtimeSettings& R = c.realtime;
    rt.Integer("tick_us", R.tick_us, 100, 100000);
    rt.Integer("catchup_ticks", R.catchup_ticks, 1, 10000);
    rt.Bool("sched_fifo", R.sched_fifo);
    rt.Integer("priority", R.priority, 1, 99);
    rt.Bool("lock_memory", R.lock_memory);
    rt.Integer("ring_records", R.ring_records, 64, 1 << 24);
    rt.Integer("command_queue", R.command_queue, 16, 1 << 20);
    rt.Done();
  }
  {
    Reader t(r.Object("telemetry"), "telemetry");
    t.Number("sample_hz", c.telemetry.sample_hz, 0.1, 1e6);
    t.Number("frame_hz", c.telemetry.frame_hz, 0.1, 1000);
    t.Number("status_hz", c.telemetry.status_hz, 0.01, 100);
    t.Done();
  }
  {
    Reader rec(r.Object("recording"), "recording");
    rec.Bool("enabled", c.recording.enabled);
    rec.Number("sample_hz", c.recording.sample_hz, 0.1, 1e6);
    rec.Integer("max_rows", c.recording.max_rows, 1, 100'000'000);
    rec.String("dir", c.recording.dir);
    rec.Done();
  }
  r.Done();
  return c;
}

}  // namespace haptics::server
