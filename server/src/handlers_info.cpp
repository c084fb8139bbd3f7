#include <fstream>
#include <sstream>

#include "haptics/config.h"
#include "haptics/environment.h"
#include "handlers.h"
#include "openapi.h"
#include "problem.h"
#include "static_files.h"

namespace haptics::server {

using nlohmann::json;

namespace {

// Every example is loaded and written back by the core, so each carries every key at
// the core's default: the dashboard takes its defaults from here and holds none.
json Complete(const json& environment) { return ToJson(*LoadEnvironment(environment)); }

json MaterialsJson() {
  json presets = json::array();
  for (const auto& name : PresetNames()) {
    presets.push_back({{"name", name},
                       {"paper_stiffness", PaperStiffness(name)},
                       {"environment", Complete({{"type", "preset"}, {"name", name}})}});
  }
  const json gel = {{"type", "preset"}, {"name", "gel"}}, steel = {{"type", "preset"}, {"name", "steel"}};
  json network = Complete({{"type", "kelvin_voigt"}});  // for its surface
  network = {{"type", "network"}, {"model", "<experiment id with a model>"}, {"shift", 0.0}, {"surface", network["surface"]}};
  return {{"presets", presets},
          {"types", {"preset", "kelvin_voigt", "hunt_crossley", "piecewise", "layered", "network"}},
          {"examples",
           {{"kelvin_voigt", Complete({{"type", "kelvin_voigt"}})},
            {"hunt_crossley", Complete({{"type", "hunt_crossley"}})},
            {"piecewise", Complete({{"type", "piecewise"}, {"points", {{0, 2000}, {0.001, 10000}}}})},
            {"layered", Complete({{"type", "layered"},
                                  {"layers", {{{"surface", 0.001}, {"environment", gel}},
                                              {{"surface", 0.0015}, {"environment", steel}}}}})},
            {"network", network}}}};
}

json ProfilesJson() {
  json profiles = json::array();
  for (const char* type : {"sinusoid", "ramp", "step", "chirp", "table", "live"}) {
    json profile = {{"type", type}};
    if (std::string_view(type) == "table") profile["points"] = {{0.0, 0.0}, {1.0, 5.0}, {3.0, 10.0}};
    profiles.push_back(ToJson(LoadOperator({{"profile", profile}}))["profile"]);
  }
  return {{"profiles", profiles}, {"hand", ToJson(LoadOperator(json::object()))["hand"]}};
}

HttpResponse StaticFile(const std::string& root, const Target& t) {
  const auto file = ResolveStaticPath(root, t.encoded_path);
  if (!file) return Problem(404, "not-found", "no such file");
  std::ifstream in(*file, std::ios::binary);
  if (!in) return Problem(404, "not-found", "no such file");
  std::ostringstream ss;
  ss << in.rdbuf();
  HttpResponse r;
  r.content_type = std::string(MimeType(file->filename().string()));
  r.body = ss.str();
  r.headers.emplace_back("X-Content-Type-Options", "nosniff");
  return r;
}

}  // namespace

void AddInfoRoutes(Router& router, const Services& s) {
  router.Add({"GET", "/api/v1/health", "Liveness and real-time status", [&s](RouteContext&) {
                return JsonResponse({{"status", "ok"},
                                     {"uptime_s", static_cast<double>(MonotonicNs() - s.start_ns) * 1e-9},
                                     {"experiments", s.experiments.size()},
                                     {"realtime",
                                      {{"sched_fifo", s.rt.sched_fifo_granted()},
                                       {"memory_locked", s.rt.memory_locked()},
                                       {"cpus_kept_awake", s.rt.cpus_kept_awake()},
                                       {"workers", WorkersJson(s.rt)}}}});
              }});
  router.Add({"GET", "/api/v1/materials", "Material presets and environment types",
              [](RouteContext&) { return JsonResponse(MaterialsJson()); }});
  router.Add({"GET", "/api/v1/profiles", "Operator force profiles with their defaults",
              [](RouteContext&) { return JsonResponse(ProfilesJson()); }});
  router.Add({"GET", "/api/v1/config/default", "The default experiment configuration (Table I)",
              [](RouteContext&) { return JsonResponse(DefaultConfigJson()); }});
  router.Add({"GET", "/api/v1/experiments/{id}/stream", "WebSocket telemetry and operator input",
              [](RouteContext&) {
                HttpResponse r = Problem(426, "upgrade", "this is a WebSocket endpoint: connect with Upgrade: websocket");
                r.headers.emplace_back("Upgrade", "websocket");
                return r;
              },
              101});
  router.Add({"GET", "/api/v1/foxglove", "Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1)",
              [](RouteContext&) {
                HttpResponse r = Problem(426, "upgrade",
                                         "this is a WebSocket endpoint: connect with Upgrade: websocket and "
                                         "Sec-WebSocket-Protocol: foxglove.websocket.v1");
                r.headers.emplace_back("Upgrade", "websocket");
                return r;
              },
              101});
  router.Add({"GET", "/metrics", "Prometheus metrics", [&s](RouteContext&) {
                HttpResponse r;
                r.content_type = "text/plain; version=0.0.4; charset=utf-8";
                r.body = MetricsText(s.rt, s.experiments.SnapshotAll(), s.counters);
                return r;
              }});
  router.Add({"GET", "/api/v1/openapi.json", "This document",
              [&s](RouteContext&) { return JsonResponse(OpenApi(s.router.routes())); }});
  router.Add({"GET", "/", "The web UI (web root index.html)",
              [&s](RouteContext& c) { return StaticFile(s.config.web_root, c.target); }});
  router.Add({"GET", "/{path}", "Static files from the web root",
              [&s](RouteContext& c) { return StaticFile(s.config.web_root, c.target); }});
}

}  // namespace haptics::server
