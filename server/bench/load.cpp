// Load benchmark: for each N, runs N experiments in a real server (in this process, on
// a loopback ephemeral port) with one streaming WebSocket client each, and reports over
// a measurement window: the simulated/wall ratio, skipped steps and overruns, frame
// drops, telemetry latency step → client (p50/p99), per real-time worker what it
// carried, and the live-operator latency. Bounded in count (N ≤ 256) and time.
//
//   haptic-load-bench [--n 1,32,64,128,256] [--seconds 10] [--warmup 1] [--frame-hz 30]
//                     [--sample-hz 1000] [--format binary32|binary64|json] [--workers 0]
//                     [--max-load X] [--operator-hz 10] [--recording-dir DIR|off]
//                     [--ring-records 8192] [--lock-memory 1|0] [--keep-cpus-awake 1|0]
//
// Recordings stream to disk as the shipped configuration has them (config/server.json:
// recording.dir): by default into a new temporary directory, removed after each N;
// `--recording-dir off` runs without files.
//
// Wire bytes: each client counts the payload bytes of its telemetry messages and the
// rows they carry (JSON: the rows array's length; binary: the header's row count);
// B/row is their ratio over the measurement window, headers included (WebSocket
// framing, 2 to 10 bytes per message, is not counted).
//
// Latency: each telemetry frame carries the CLOCK_MONOTONIC time of the step of its
// first and last row ("mono_ns"); the client subtracts them from its receive time. The
// newest row's latency is the pipeline delay; the oldest adds the batching (1/frame_hz).
//
// Operator latency: one more client, on load-0 (whose operator profile is `live`),
// sends {"type":"operator","f_h":v} `operator-hz` times a second, each v new, and
// measures the time from sending to the first telemetry frame whose newest row has
// f_h = v; it counts the frames that arrived in between without it. It reads JSON.
//
// Target (at N = 256): sim/wall ≥ 0.999 for every experiment, skipped steps ≤ 0.1 % of
// the steps owed, newest-row latency p99 ≤ 10 ms, no frame dropped, and the clients
// received at least 99 % of the frames due (N · frame_hz · window: a frame never built
// is not a drop, so this is counted apart).
#include <spdlog/spdlog.h>

#include <pthread.h>
#include <stdlib.h>

#include <algorithm>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app.h"
#include "net.h"
#include "rt_loop.h"
#include "telemetry_frame.h"

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using haptics::server::MonotonicNs;

namespace {

struct Samples {
  std::vector<double> newest_ms, oldest_ms;
  long long frames = 0;
  long long bytes = 0, rows = 0;  //!< telemetry payload bytes and the rows they carry
};

// A binary frame's little-endian integer at `offset` (the layout: telemetry_frame.h).
template <typename T>
T ReadLe(const unsigned char* p, std::size_t offset) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(p[offset + i]) << (8 * i);
  return static_cast<T>(v);
}

class Client : public std::enable_shared_from_this<Client> {
 public:
  Client(net::io_context& ioc, Samples& out) : ws_(ioc), out_(out) {}
  virtual ~Client() = default;
  void Connect(unsigned short port, const std::string& path, const std::string& subscribe) {
    beast::get_lowest_layer(ws_).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true));
    ws_.handshake("127.0.0.1:" + std::to_string(port), path);
    ws_.write(net::buffer(subscribe));
    DoRead();
  }
  void Close() {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }
  bool measuring = false;

 protected:
  virtual void OnTelemetry(std::string_view, std::int64_t) {}
  websocket::stream<beast::tcp_stream> ws_;

 private:
  void DoRead() {
    ws_.async_read(buf_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->OnRead(ec); });
  }
  void OnRead(beast::error_code ec) {
    if (ec) return;
    const std::int64_t now = MonotonicNs();
    const std::string_view text(static_cast<const char*>(buf_.data().data()), buf_.size());
    long long first = 0, last = 0, rows = -1;
    if (ws_.got_binary() && text.size() >= 40 && text.starts_with("HTEL")) {
      const auto* p = reinterpret_cast<const unsigned char*>(text.data());
      rows = ReadLe<std::uint32_t>(p, 12);
      first = ReadLe<std::int64_t>(p, 24);
      last = ReadLe<std::int64_t>(p, 32);
    } else if (const auto at = text.find("\"mono_ns\":["); at != std::string_view::npos &&
                                                              text.starts_with("{\"type\":\"telemetry\"")) {
      std::sscanf(text.data() + at + 11, "%lld,%lld", &first, &last);
      // Rows are flat arrays of numbers: one '[' each after "rows":[.
      const auto r = text.find("\"rows\":[");
      rows = r == std::string_view::npos ? 0 : std::count(text.begin() + static_cast<std::ptrdiff_t>(r + 8), text.end(), '[');
      OnTelemetry(text, now);
    }
    if (measuring && rows >= 0) {
      out_.newest_ms.push_back(static_cast<double>(now - last) * 1e-6);
      out_.oldest_ms.push_back(static_cast<double>(now - first) * 1e-6);
      ++out_.frames;
      out_.bytes += static_cast<long long>(text.size());
      out_.rows += rows;
    }
    buf_.consume(buf_.size());
    DoRead();
  }
  beast::flat_buffer buf_;
  Samples& out_;
};

// The operator: sends a new live force now and then; measures until a frame shows it.
class OperatorClient : public Client {
 public:
  using Client::Client;
  std::vector<double> latency_ms;
  long long frames_without = 0, unanswered = 0;

  void Send(double value) {
    if (pending_) ++unanswered;
    value_ = value;
    pending_ = true;
    between_ = 0;
    sent_ns_ = MonotonicNs();
    const std::string msg = "{\"type\":\"operator\",\"f_h\":" + std::to_string(value) + "}";
    beast::error_code ec;
    ws_.write(net::buffer(msg), ec);
  }

 protected:
  void OnTelemetry(std::string_view text, std::int64_t now) override {
    if (!pending_) return;
    const auto j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || j["rows"].empty()) return;
    const auto& fields = j["fields"];
    const auto f = std::find(fields.begin(), fields.end(), "f_h") - fields.begin();
    const double f_h = j["rows"].back()[static_cast<std::size_t>(f)].get<double>();
    if (std::abs(f_h - value_) > 1e-9) {
      ++between_;
      return;
    }
    pending_ = false;
    latency_ms.push_back(static_cast<double>(now - sent_ns_) * 1e-6);
    frames_without = std::max(frames_without, between_);
  }

 private:
  double value_ = 0;
  bool pending_ = false;
  long long between_ = 0;
  std::int64_t sent_ns_ = 0;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// This process's resident set (VmRSS of /proc/self/status) [MB], 0 if unreadable.
double ResidentMegabytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtod(line.c_str() + 6, nullptr) / 1024.0;  // kB
  }
  return 0.0;
}

haptics::server::HttpRequest Req(std::string method, std::string target, std::string body = "") {
  haptics::server::HttpRequest r{std::move(method), std::move(target), std::move(body)};
  r.host = "127.0.0.1";
  r.content_type = "application/json";
  return r;
}

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stoi(item));
  return out;
}

// The loop's own counters of every experiment, read at one instant.
struct Counters {
  long long steps = 0, skipped = 0, overruns = 0, drops = 0;
  int worker = -1;
  double step_p50_ns = 0;
};
std::vector<Counters> Read(haptics::server::App& app, const std::vector<std::string>& ids) {
  std::vector<Counters> out(ids.size());
  for (const auto& [e, subs] : app.experiments().SnapshotAll()) {
    const auto it = std::find(ids.begin(), ids.end(), e->id);
    if (it == ids.end()) continue;
    Counters& c = out[static_cast<std::size_t>(it - ids.begin())];
    const auto& st = e->slot->stats;
    c.steps = st.steps.load();
    c.skipped = st.skipped_steps.load();
    c.overruns = st.overruns.load();
    c.worker = e->slot->worker.load();
    c.step_p50_ns = st.step_ns.Quantile(0.5);
    for (const auto& s : subs) c.drops += s->dropped_frames.load();
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> ns = {1, 32, 64, 128, 256};
  double seconds = 10, warmup = 1, frame_hz = 30, sample_hz = 1000, max_load = -1, operator_hz = 10;
  int workers = 0, ring_records = 0, lock_memory = -1, keep_cpus_awake = -1;
  std::string format = "binary32", recording_dir;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--n") ns = ParseList(v);
    else if (a == "--seconds") seconds = std::stod(v);
    else if (a == "--warmup") warmup = std::stod(v);
    else if (a == "--frame-hz") frame_hz = std::stod(v);
    else if (a == "--sample-hz") sample_hz = std::stod(v);
    else if (a == "--workers") workers = std::stoi(v);
    else if (a == "--max-load") max_load = std::stod(v);
    else if (a == "--operator-hz") operator_hz = std::stod(v);
    else if (a == "--format") format = v;
    else if (a == "--recording-dir") recording_dir = v;
    else if (a == "--ring-records") ring_records = std::stoi(v);
    else if (a == "--lock-memory") lock_memory = std::stoi(v);
    else if (a == "--keep-cpus-awake") keep_cpus_awake = std::stoi(v);
    else {
      std::fprintf(stderr,
                   "usage: haptic-load-bench [--n 1,32,64,128,256] [--seconds 10] [--warmup 1] [--frame-hz 30]\n"
                   "                         [--sample-hz 1000] [--format binary32|binary64|json] [--workers 0]\n"
                   "                         [--max-load X] [--operator-hz 10] [--recording-dir DIR|off]\n"
                   "                         [--ring-records 8192] [--lock-memory 1|0] [--keep-cpus-awake 1|0]\n");
      return 2;
    }
  }
  if (!haptics::server::ParseFormat(format)) {
    std::fprintf(stderr, "--format must be one of %s (got \"%s\")\n", std::string(haptics::server::FormatNames()).c_str(),
                 format.c_str());
    return 2;
  }
  std::printf("format: %s\n", format.c_str());
  std::printf("cores kept awake (realtime.keep_cpus_awake): %s\n", keep_cpus_awake > 0 ? "yes" : "no");
  std::string temp_dir;
  if (recording_dir.empty()) {
    std::string pattern = (std::filesystem::temp_directory_path() / "haptic-load-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      std::fprintf(stderr, "cannot create a temporary recording directory: %s\n", pattern.c_str());
      return 1;
    }
    recording_dir = temp_dir = pattern;
  }
  if (recording_dir == "off") recording_dir.clear();
  std::printf("recording files: %s\n", recording_dir.empty() ? "off" : (recording_dir + (temp_dir.empty() ? "" : " (temporary)")).c_str());
  seconds = std::clamp(seconds, 0.5, 120.0);
  warmup = std::clamp(warmup, 0.0, 30.0);
  operator_hz = std::clamp(operator_hz, 0.0, 100.0);
  spdlog::set_level(spdlog::level::warn);
  std::printf("%4s %9s %9s %9s %8s %8s %6s %13s %9s %9s %9s %8s %7s %8s %8s %6s\n", "N", "ratio_min", "ratio_avg",
              "skipped", "skip_%", "overruns", "drops", "frames/expect", "lat_p50", "lat_p99", "old_p99", "step_p50", "B/row",
              "op_p50", "op_p99", "op_btw");
  bool target_run = false, target_met = false;
  std::string target_why;
  for (const int n : ns) {
    if (n < 1 || n > 256) continue;
    haptics::server::ServerConfig cfg;
    cfg.port = 0;
    cfg.recording.dir = recording_dir.empty() ? "" : (std::filesystem::path(recording_dir) / ("n" + std::to_string(n))).string();
    cfg.limits.max_experiments = n + 1;
    cfg.limits.connections = n + 16;
    cfg.limits.connections_per_client = n + 16;  // every client of the bench is 127.0.0.1
    cfg.token = "";                              // requests go straight to App::Handle
    cfg.telemetry.frame_hz = frame_hz;
    cfg.telemetry.sample_hz = sample_hz;
    cfg.realtime.workers = workers;
    if (ring_records > 0) cfg.realtime.ring_records = ring_records;
    if (lock_memory >= 0) cfg.realtime.lock_memory = lock_memory != 0;
    if (keep_cpus_awake >= 0) cfg.realtime.keep_cpus_awake = keep_cpus_awake != 0;
    if (max_load >= 0) cfg.realtime.max_load = max_load, cfg.realtime.tick_budget = std::max(cfg.realtime.tick_budget, max_load);
    auto app = std::make_unique<haptics::server::App>(cfg);
    net::io_context server_ioc{1};
    std::shared_ptr<void> listener;
    const unsigned short port = haptics::server::StartListener(server_ioc, *app, listener);
    app->Start();
    std::thread server_thread([&] {
      pthread_setname_np(pthread_self(), "bench-server-io");
      server_ioc.run();
    });

    app->Handle(Req("POST", "/api/v1/experiments/default/pause"));
    std::vector<std::string> ids;
    std::string refused;
    for (int i = 0; i < n; ++i) {
      const std::string id = "load-" + std::to_string(i);
      // load-0 takes live operator input (f_h is exactly the value sent: no hand damping).
      const std::string config =
          i == 0 && operator_hz > 0 ? ",\"config\":{\"operator\":{\"profile\":{\"type\":\"live\"},\"hand\":{\"damping\":0}}}" : "";
      const auto r = app->Handle(Req("POST", "/api/v1/experiments", "{\"id\":\"" + id + "\"" + config + "}"));
      if (r.status != 201) {
        refused = "experiment " + std::to_string(i) + " refused (" + std::to_string(r.status) + "): " +
                  nlohmann::json::parse(r.body).value("detail", r.body);
        break;
      }
      ids.push_back(id);
    }
    net::io_context client_ioc{1};
    Samples samples, operator_samples;
    std::vector<std::shared_ptr<Client>> clients;
    const std::string sub = "{\"type\":\"subscribe\",\"sample_hz\":" + std::to_string(sample_hz) +
                            ",\"frame_hz\":" + std::to_string(frame_hz) + "}";
    for (const auto& id : ids) {
      auto c = std::make_shared<Client>(client_ioc, samples);
      c->Connect(port, "/api/v1/experiments/" + id + "/stream?format=" + format, sub);
      clients.push_back(c);
    }
    std::shared_ptr<OperatorClient> op;
    if (operator_hz > 0 && !ids.empty()) {
      op = std::make_shared<OperatorClient>(client_ioc, operator_samples);
      op->Connect(port, "/api/v1/experiments/" + ids[0] + "/stream", sub);
    }
    std::thread client_thread([&] {
      pthread_setname_np(pthread_self(), "bench-clients");
      client_ioc.run();
    });
    std::this_thread::sleep_for(std::chrono::duration<double>(warmup));

    // Measurement window: deltas of the loop's own counters.
    const auto before = Read(*app, ids);
    std::vector<long long> worker_overruns0;
    for (std::size_t w = 0; w < app->rt().worker_count(); ++w) worker_overruns0.push_back(app->rt().worker(w).stats().overruns.load());
    net::post(client_ioc, [&] { for (auto& c : clients) c->measuring = true; });
    const std::int64_t t0 = MonotonicNs();
    const std::int64_t end = t0 + static_cast<std::int64_t>(seconds * 1e9);
    for (int k = 1; MonotonicNs() < end; ++k) {
      const std::int64_t next = operator_hz > 0 ? t0 + static_cast<std::int64_t>(k * 1e9 / operator_hz) : end;
      std::this_thread::sleep_for(std::chrono::nanoseconds(std::max<std::int64_t>(0, std::min(next, end) - MonotonicNs())));
      if (op && MonotonicNs() < end) net::post(client_ioc, [op, k] { op->Send(1.0 + 0.001 * k); });
    }
    const std::int64_t t1 = MonotonicNs();
    const auto after = Read(*app, ids);
    const double rss_mb = ResidentMegabytes();
    net::post(client_ioc, [&] { for (auto& c : clients) c->measuring = false; });

    const double wall = static_cast<double>(t1 - t0) * 1e-9;
    const std::size_t W = app->rt().worker_count();
    struct PerWorker { int experiments = 0; long long steps = 0, skipped = 0; double busy = 0; };
    std::vector<PerWorker> per(W);
    double rmin = ids.empty() ? 0 : 1e9, rsum = 0, p50sum = 0;
    long long overruns = 0, skipped = 0, drops = 0, steps = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const long long d = after[i].steps - before[i].steps;
      const double ratio = static_cast<double>(d) * 1e-4 / wall;
      rmin = std::min(rmin, ratio);
      rsum += ratio;
      steps += d;
      overruns += after[i].overruns - before[i].overruns;
      skipped += after[i].skipped - before[i].skipped;
      drops += after[i].drops - before[i].drops;
      p50sum += after[i].step_p50_ns;
      const int w = after[i].worker;
      if (w >= 0 && static_cast<std::size_t>(w) < W) {
        PerWorker& p = per[static_cast<std::size_t>(w)];
        p.experiments += 1;
        p.steps += d;
        p.skipped += after[i].skipped - before[i].skipped;
        p.busy += static_cast<double>(d) * after[i].step_p50_ns * 1e-9 / wall;
      }
    }
    client_ioc.stop();
    client_thread.join();
    const double skip_pct = steps + skipped > 0 ? 100.0 * static_cast<double>(skipped) / static_cast<double>(steps + skipped) : 0;
    const long long expected = static_cast<long long>(static_cast<double>(ids.size()) * frame_hz * wall);
    const double lat_p99 = Quantile(samples.newest_ms, 0.99);
    std::vector<double> op_ms = op ? op->latency_ms : std::vector<double>{};
    char frames[32];
    std::snprintf(frames, sizeof frames, "%lld/%lld", samples.frames, expected);
    std::printf("%4zu %9.4f %9.4f %9lld %8.4f %8lld %6lld %13s %9.2f %9.2f %9.2f %8.0f %7.1f %8.2f %8.2f %6lld\n", ids.size(), rmin,
                ids.empty() ? 0 : rsum / static_cast<double>(ids.size()), skipped, skip_pct, overruns, drops, frames,
                Quantile(samples.newest_ms, 0.5), lat_p99, Quantile(samples.oldest_ms, 0.99),
                ids.empty() ? 0 : p50sum / static_cast<double>(ids.size()),
                samples.rows ? static_cast<double>(samples.bytes) / static_cast<double>(samples.rows) : 0.0,
                Quantile(op_ms, 0.5), Quantile(op_ms, 0.99),
                op ? op->frames_without : 0);
    for (std::size_t w = 0; w < W; ++w) {
      const auto& ls = app->rt().worker(w).stats();
      std::printf("       worker %zu: %3d experiments, %9lld steps, %6lld skipped, busy %.3f s/s (steps x p50), "
                  "%lld overruns, max tick work %.2f ms, max lag %.2f ms\n",
                  w, per[w].experiments, per[w].steps, per[w].skipped, per[w].busy, ls.overruns.load() - worker_overruns0[w],
                  static_cast<double>(ls.max_tick_work_ns.load()) * 1e-6, static_cast<double>(ls.max_lag_ns.load()) * 1e-6);
    }
    if (op) {
      std::printf("       operator: %zu inputs answered, %lld unanswered before the next, at most %lld frames without it\n",
                  op_ms.size(), op->unanswered, op->frames_without);
    }
    std::printf("       memory: RSS %.1f MB at the window's end (the server with %zu experiments and their recordings, "
                "and the clients), %.2f MB per experiment\n",
                rss_mb, ids.size(), ids.empty() ? 0.0 : rss_mb / static_cast<double>(ids.size()));
    if (!refused.empty()) std::printf("       %s\n", refused.c_str());
    std::fflush(stdout);
    if (n == 256) {
      target_run = true;
      std::vector<std::string> missed;
      if (static_cast<int>(ids.size()) < n) missed.push_back("admitted " + std::to_string(ids.size()) + " of 256");
      if (rmin < 0.999) missed.push_back("sim/wall min " + std::to_string(rmin));
      if (skip_pct > 0.1) missed.push_back("skipped " + std::to_string(skip_pct) + " %");
      if (lat_p99 > 10) missed.push_back("latency p99 " + std::to_string(lat_p99) + " ms");
      if (drops > 0) missed.push_back(std::to_string(drops) + " frames dropped");
      if (static_cast<double>(samples.frames) < 0.99 * static_cast<double>(expected)) {
        missed.push_back("frames received " + std::string(frames));
      }
      target_met = missed.empty();
      for (const auto& m : missed) target_why += (target_why.empty() ? "" : ", ") + m;
    }
    for (auto& c : clients) c->Close();
    if (op) op->Close();
    clients.clear();
    haptics::server::StopListener(listener);
    app->Shutdown();
    server_ioc.stop();
    server_thread.join();
    app.reset();
    if (!temp_dir.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(cfg.recording.dir, ec);
    }
  }
  if (!temp_dir.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(temp_dir, ec);
  }
  if (target_run) {
    std::printf("%s (N = 256: sim/wall >= 0.999, skipped <= 0.1 %%, newest-row p99 <= 10 ms, no drops, "
                "frames received >= 99 %% of expected)%s%s\n",
                target_met ? "target met" : "target NOT met", target_met ? "" : ": ", target_why.c_str());
  }
  return 0;
}
