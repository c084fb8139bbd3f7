// Load benchmark: for each N, runs N experiments in a real
// server (in this process, on a loopback ephemeral port) with one streaming WebSocket
// client each, and reports the simulated/wall ratio, overruns, drops and telemetry
// latency step → client (p50/p99) over a measurement window. Bounded in count and time.
//
//   haptic-load-bench [--n 1,8,16,32] [--seconds 5] [--warmup 1] [--frame-hz 30] [--sample-hz 1000]
//                     [--format binary32|binary64|json]
//
// Wire bytes: each client counts the payload bytes of its telemetry messages and the
// rows they carry (JSON: the rows array's length; binary: the header's row count);
// B/row is their ratio over the measurement window, headers included (WebSocket
// framing, 2 to 10 bytes per message, is not counted).
//
// Latency: each telemetry frame carries the CLOCK_MONOTONIC time of the step of its
// first and last row ("mono_ns"); the client subtracts them from its receive time. The
// newest row's latency is the pipeline delay; the oldest adds the batching (1/frame_hz).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>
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
  void Connect(unsigned short port, const std::string& path, const std::string& subscribe) {
    beast::get_lowest_layer(ws_).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    ws_.handshake("127.0.0.1:" + std::to_string(port), path);
    ws_.write(net::buffer(subscribe));
    DoRead();
  }
  void Close() {
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }
  bool measuring = false;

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
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buf_;
  Samples& out_;
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

haptics::server::HttpRequest Req(std::string method, std::string target, std::string body = "") {
  haptics::server::HttpRequest r{std::move(method), std::move(target), std::move(body)};
  r.host = "127.0.0.1";
  r.content_type = "application/json";
  return r;
}

nlohmann::json Get(haptics::server::App& app, const std::string& target) {
  return nlohmann::json::parse(app.Handle(Req("GET", target)).body);
}

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stoi(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> ns = {1, 8, 16, 32};
  double seconds = 5, warmup = 1, frame_hz = 30, sample_hz = 1000;
  std::string format = "binary32";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--n") ns = ParseList(v);
    else if (a == "--seconds") seconds = std::stod(v);
    else if (a == "--warmup") warmup = std::stod(v);
    else if (a == "--frame-hz") frame_hz = std::stod(v);
    else if (a == "--sample-hz") sample_hz = std::stod(v);
    else if (a == "--format") format = v;
    else {
      std::fprintf(stderr, "usage: haptic-load-bench [--n 1,8,16,32] [--seconds 5] [--warmup 1] [--frame-hz 30] [--sample-hz 1000] [--format binary32|binary64|json]\n");
      return 2;
    }
  }
  if (!haptics::server::ParseFormat(format)) {
    std::fprintf(stderr, "--format must be one of %s (got \"%s\")\n", std::string(haptics::server::FormatNames()).c_str(),
                 format.c_str());
    return 2;
  }
  std::printf("format: %s\n", format.c_str());
  seconds = std::clamp(seconds, 0.5, 120.0);
  warmup = std::clamp(warmup, 0.0, 30.0);
  spdlog::set_level(spdlog::level::warn);
  std::printf("%4s %9s %9s %9s %8s %8s %8s %10s %10s %10s %10s %9s %9s %7s\n", "N", "ratio_min", "ratio_avg", "overruns",
              "skipped", "drops", "frames", "lat_p50ms", "lat_p99ms", "old_p50ms", "old_p99ms", "step_p50", "step_p99", "B/row");
  bool target_met = false, target_run = false;
  for (const int n : ns) {
    if (n < 1 || n > 256) continue;
    haptics::server::ServerConfig cfg;
    cfg.port = 0;
    cfg.recording.dir = "";
    cfg.limits.max_experiments = n + 1;
    cfg.limits.connections = n + 16;
    cfg.limits.connections_per_client = n + 16;  // every client of the bench is 127.0.0.1
    cfg.token = "";                              // requests go straight to App::Handle
    cfg.telemetry.frame_hz = frame_hz;
    cfg.telemetry.sample_hz = sample_hz;
    auto app = std::make_unique<haptics::server::App>(cfg);
    net::io_context server_ioc{1};
    std::shared_ptr<void> listener;
    const unsigned short port = haptics::server::StartListener(server_ioc, *app, listener);
    app->Start();
    std::thread server_thread([&] { server_ioc.run(); });

    app->Handle(Req("POST", "/api/v1/experiments/default/pause"));
    std::vector<std::string> ids;
    for (int i = 0; i < n; ++i) {
      const auto r = app->Handle(Req("POST", "/api/v1/experiments", "{\"id\":\"load-" + std::to_string(i) + "\"}"));
      if (r.status != 201) {
        std::fprintf(stderr, "create failed: %s\n", r.body.c_str());
        return 1;
      }
      ids.push_back("load-" + std::to_string(i));
    }
    net::io_context client_ioc{1};
    Samples samples;
    std::vector<std::shared_ptr<Client>> clients;
    const std::string sub = "{\"type\":\"subscribe\",\"sample_hz\":" + std::to_string(sample_hz) +
                            ",\"frame_hz\":" + std::to_string(frame_hz) + "}";
    for (const auto& id : ids) {
      auto c = std::make_shared<Client>(client_ioc, samples);
      c->Connect(port, "/api/v1/experiments/" + id + "/stream?format=" + format, sub);
      clients.push_back(c);
    }
    std::thread client_thread([&] { client_ioc.run(); });
    std::this_thread::sleep_for(std::chrono::duration<double>(warmup));

    // Measurement window: deltas of the loop counters.
    struct Snap { long long steps, overruns, skipped, drops; };
    auto snap = [&](const std::string& id) {
      const auto e = Get(*app, "/api/v1/experiments/" + id);
      return Snap{e["stats"]["steps"].get<long long>(), e["stats"]["overruns"].get<long long>(),
                  e["stats"]["skipped_steps"].get<long long>(), e["drops"]["frames"].get<long long>()};
    };
    std::vector<Snap> before;
    for (const auto& id : ids) before.push_back(snap(id));
    net::post(client_ioc, [&] { for (auto& c : clients) c->measuring = true; });
    const std::int64_t t0 = MonotonicNs();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    const std::int64_t t1 = MonotonicNs();
    std::vector<Snap> after;
    for (const auto& id : ids) after.push_back(snap(id));
    net::post(client_ioc, [&] { for (auto& c : clients) c->measuring = false; });
    const auto last = Get(*app, "/api/v1/experiments/" + ids.back());

    const double wall = static_cast<double>(t1 - t0) * 1e-9;
    double rmin = 1e9, rsum = 0;
    long long overruns = 0, skipped = 0, drops = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const double ratio = static_cast<double>(after[i].steps - before[i].steps) * 1e-4 / wall;
      rmin = std::min(rmin, ratio);
      rsum += ratio;
      overruns += after[i].overruns - before[i].overruns;
      skipped += after[i].skipped - before[i].skipped;
      drops += after[i].drops - before[i].drops;
    }
    client_ioc.stop();
    client_thread.join();
    Samples s;
    std::swap(s, samples);
    std::printf("%4d %9.4f %9.4f %9lld %8lld %8lld %8lld %10.2f %10.2f %10.2f %10.2f %9.0f %9.0f %7.1f\n", n, rmin,
                rsum / static_cast<double>(n), overruns, skipped, drops, s.frames, Quantile(s.newest_ms, 0.5),
                Quantile(s.newest_ms, 0.99), Quantile(s.oldest_ms, 0.5), Quantile(s.oldest_ms, 0.99),
                last["stats"]["step_ns"]["p50"].get<double>(), last["stats"]["step_ns"]["p99"].get<double>(),
                s.rows ? static_cast<double>(s.bytes) / static_cast<double>(s.rows) : 0.0);
    std::fflush(stdout);
    if (n >= 32) {
      target_run = true;
      target_met = target_met || rmin >= 0.99;
    }
    for (auto& c : clients) c->Close();
    clients.clear();
    haptics::server::StopListener(listener);
    app->Shutdown();
    server_ioc.stop();
    server_thread.join();
    app.reset();
  }
  if (target_run) std::printf("target (>= 32 experiments at sim/wall >= 0.99): %s\n", target_met ? "met" : "NOT met");
  return 0;
}
