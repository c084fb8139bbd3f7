// Server pieces without sockets: path normalization, route table vs OpenAPI, handlers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <unistd.h>

#include "app.h"
#include "openapi.h"
#include "problem.h"
#include "request.h"
#include "ws_common.h"
#include "ws_protocol.h"
#include "haptics/check.h"
#include "static_files.h"

namespace haptics::server {
namespace {

namespace fs = std::filesystem;

TEST(Request, TargetIsDecodedByBoostUrl) {
  const Target t = ParseTarget("/api/v1/experiments/a%20b/x?points=3&from=1e-3&to=%32&points=9");
  EXPECT_EQ(t.segments, (std::vector<std::string>{"api", "v1", "experiments", "a b", "x"}));
  EXPECT_EQ(t.query.at("points"), "3");  // the first of a repeated key
  EXPECT_EQ(t.query.at("to"), "2");
  EXPECT_EQ(ParseTarget("/a%2fb").segments, (std::vector<std::string>{"a/b"}));  // one segment, not two
  for (const char* bad : {"/a%", "/a%zz", "http://evil/x", "relative", ""}) {
    EXPECT_THROW(ParseTarget(bad), HttpError) << bad;
  }
}

TEST(StaticFiles, NeverOutsideRoot) {
  const fs::path tmp = fs::temp_directory_path() / ("haptics_static_" + std::to_string(::getpid()));
  fs::create_directories(tmp / "web" / "sub");
  std::ofstream(tmp / "web" / "index.html") << "x";
  std::ofstream(tmp / "web" / "sub" / "a.js") << "x";
  std::ofstream(tmp / "secret") << "x";
  const fs::path root = tmp / "web";
  EXPECT_EQ(ResolveStaticPath(root, "/"), fs::canonical(root / "index.html"));
  EXPECT_EQ(ResolveStaticPath(root, "/sub/a.js"), fs::canonical(root / "sub" / "a.js"));
  EXPECT_EQ(ResolveStaticPath(root, "/sub/./a.js"), fs::canonical(root / "sub" / "a.js"));
  for (const char* bad : {"/../secret", "/sub/../../secret", "/%2e%2e/secret", "/..%2fsecret", "/..\\secret",
                          "/%5c..%5csecret", "/index.html%00", "/.hidden", "relative", "", "/sub/..", "/nope"}) {
    EXPECT_FALSE(ResolveStaticPath(root, bad)) << bad;
  }
  EXPECT_EQ(MimeType("a.html"), "text/html; charset=utf-8");
  EXPECT_EQ(MimeType("a.JS"), "text/javascript; charset=utf-8");
  EXPECT_EQ(MimeType("a.bin"), "application/octet-stream");
  fs::remove_all(tmp);
}

// A request as a browser on the same machine sends it.
HttpRequest Req(std::string method, std::string target, std::string body = "", std::string authorization = "") {
  HttpRequest r{std::move(method), std::move(target), std::move(body), std::move(authorization)};
  r.host = "127.0.0.1:8080";
  if (!r.body.empty()) r.content_type = "application/json";
  return r;
}

ServerConfig TestConfig() {
  ServerConfig c;
  c.realtime.sched_fifo = false;
  c.realtime.lock_memory = false;
  c.recording.dir = "";
  c.token = "";
  c.limits.max_experiments = 3;
  return c;
}

// The routes the issue lists: each must be in the table and in the OpenAPI document,
// and the document must hold nothing the table does not serve.
TEST(Routes, TableEqualsOpenApiAndIssueList) {
  App app(TestConfig());
  const std::set<std::string> issue = {
      "GET /api/v1/health", "GET /api/v1/materials", "GET /api/v1/profiles", "GET /api/v1/config/default",
      "GET /api/v1/experiments", "POST /api/v1/experiments", "GET /api/v1/experiments/{id}",
      "PATCH /api/v1/experiments/{id}", "DELETE /api/v1/experiments/{id}", "POST /api/v1/experiments/{id}/start",
      "POST /api/v1/experiments/{id}/pause", "POST /api/v1/experiments/{id}/reset",
      "GET /api/v1/experiments/{id}/recording.csv", "POST /api/v1/experiments/{id}/memorize", "GET /api/v1/jobs/{id}",
      "GET /api/v1/experiments/{id}/model", "PUT /api/v1/experiments/{id}/model",
      "GET /api/v1/experiments/{id}/stiffness-curve", "GET /api/v1/experiments/{id}/stream", "GET /metrics",
      "GET /api/v1/openapi.json", "GET /"};
  std::set<std::string> served;
  for (const auto& r : app.router().routes()) served.insert(r.method + " " + r.pattern);
  std::set<std::string> documented;
  const auto doc = OpenApi(app.router().routes());
  EXPECT_EQ(doc["openapi"], "3.1.0");
  for (const auto& [path, ops] : doc["paths"].items()) {
    for (const auto& [method, op] : ops.items()) {
      std::string m = method;
      for (auto& ch : m) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      documented.insert(m + " " + path);
    }
  }
  EXPECT_EQ(served, documented);
  for (const auto& r : issue) EXPECT_TRUE(served.count(r)) << r;
}

TEST(Routes, HandlersWithoutSockets) {
  App app(TestConfig());  // not started: commands queue up, nothing steps
  auto get = [&](const std::string& target) { return app.Handle(Req("GET", target, "", "")); };
  EXPECT_EQ(get("/api/v1/health").status, 200);
  EXPECT_EQ(get("/api/v1/experiments/default").status, 200);
  EXPECT_EQ(get("/api/v1/nothing").status, 404);
  // A percent-decoded path that is not UTF-8 gets a problem, not an exception (found by
  // fuzz/fuzz_router.cpp).
  const auto bad_utf8 = get("/api/v1/%FF%FE");
  EXPECT_GE(bad_utf8.status, 400);
  EXPECT_LT(bad_utf8.status, 500);
  EXPECT_EQ(nlohmann::json::parse(bad_utf8.body)["status"], bad_utf8.status);
  EXPECT_EQ(app.Handle(Req("PATCH", "/api/v1/experiments/default", "{", "")).status, 400);
  const auto r = app.Handle(Req("PATCH", "/api/v1/experiments/default", R"({"speed": 11})", ""));
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.content_type, "application/problem+json");
  EXPECT_NE(r.body.find("\"field\":\"speed\""), std::string::npos);
  EXPECT_EQ(app.Handle(Req("DELETE", "/api/v1/health", "", "")).status, 405);
  EXPECT_EQ(app.Handle(Req("POST", "/api/v1/experiments", R"({"id":"a"})", "")).status, 201);
  EXPECT_EQ(app.Handle(Req("POST", "/api/v1/experiments", R"({"id":"b"})", "")).status, 201);
  EXPECT_EQ(app.Handle(Req("POST", "/api/v1/experiments", R"({"id":"c"})", "")).status, 409);  // limit 3
  EXPECT_EQ(app.Handle(Req("DELETE", "/api/v1/experiments/a", "", "")).status, 204);
  EXPECT_EQ(get("/api/v1/experiments/a").status, 404);
}

TEST(Routes, TokenGuardsMutatingRequests) {
  ServerConfig c = TestConfig();
  c.token = "t0k";
  App app(c);
  EXPECT_EQ(app.Handle(Req("POST", "/api/v1/experiments/default/pause", "", "")).status, 401);
  EXPECT_EQ(app.Handle(Req("POST", "/api/v1/experiments/default/pause", "", "Bearer nope")).status, 401);
  EXPECT_EQ(app.Handle(Req("POST", "/api/v1/experiments/default/pause", "", "Bearer t0k")).status, 200);
  EXPECT_EQ(app.Handle(Req("GET", "/api/v1/experiments/default", "", "")).status, 200);
}

TEST(Config, RejectsBadServerConfigNamingTheField) {
  try {
    LoadServerConfig(nlohmann::json::parse(R"({"limits": {"body_bytes": 1}})"));
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "limits.body_bytes");
  }
  EXPECT_THROW(LoadServerConfig(nlohmann::json::parse(R"({"prot": 1})")), ParamError);
  EXPECT_EQ(LoadServerConfig(nlohmann::json::object()).bind, "127.0.0.1");
}

TEST(Request, BodyParsedOnceNamesDepthAndOverflow) {
  try {
    ParseBody(R"({"a": {"b": [1, 2, 1e999]}})");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_EQ(e.path(), "a.b[2]");
  }
  try {
    ParseBody("{\"x\": " + std::string(100, '[') + std::string(100, ']') + "}");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("64"), std::string::npos);
    EXPECT_EQ(e.path().substr(0, 4), "x[0]");
  }
  EXPECT_NO_THROW(ParseBody(std::string(64, '[') + std::string(64, ']')));
  EXPECT_THROW(ParseBody(std::string(65, '[') + std::string(65, ']')), ParamError);
  EXPECT_THROW(ParseBody("{"), HttpError);
}

TEST(Request, HostAndOriginChecksAreIndependent) {
  ServerConfig c;
  c.port = 8080;
  const SitePolicy site{SiteHosts(c), {}, 8080};
  EXPECT_TRUE(HostAllowed("127.0.0.1:8080", site));
  EXPECT_TRUE(HostAllowed("LocalHost", site));
  EXPECT_TRUE(HostAllowed("[::1]:8080", site));
  EXPECT_FALSE(HostAllowed("evil:8080", site));
  EXPECT_FALSE(HostAllowed("127.0.0.1:8081", site));
  EXPECT_FALSE(HostAllowed("127.0.0.1:80:80", site));
  EXPECT_TRUE(OriginAllowed("http://localhost:8080", site));
  EXPECT_FALSE(OriginAllowed("http://evil:1234", site));
  EXPECT_FALSE(OriginAllowed("http://localhost:3000", site));
  EXPECT_FALSE(OriginAllowed("null", site));
  EXPECT_TRUE(IsJsonContentType("Application/JSON; charset=utf-8"));
  EXPECT_FALSE(IsJsonContentType("text/plain"));
  RouterOptions o;
  o.site = site;
  HttpRequest up{"GET", "/api/v1/experiments/default/stream"};
  up.host = "evil:1234";
  up.origin = "http://evil:1234";  // DNS rebinding: Origin and Host agree, both foreign
  EXPECT_THROW(ws_protocol::CheckUpgrade(up, o), HttpError);
  up.host = "127.0.0.1:8080";
  EXPECT_THROW(ws_protocol::CheckUpgrade(up, o), HttpError);
  up.origin = "http://127.0.0.1:8080";
  EXPECT_EQ(ws_protocol::CheckUpgrade(up, o).experiment, "default");
}

// Both WebSocket sessions configure their stream here; telemetry needs TCP_NODELAY
// (without it, at 256 experiments the newest-row p99 was 13-14 ms instead of 4-6 ms:
// a frame waited for the client's delayed ACK of the one before).
TEST(WsCommon, StreamsSetTcpNoDelay) {
  namespace net = boost::asio;
  net::io_context ioc;
  net::ip::tcp::acceptor acceptor(ioc, {net::ip::make_address("127.0.0.1"), 0});
  net::ip::tcp::socket client(ioc);
  client.connect(acceptor.local_endpoint());
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws(acceptor.accept());
  net::ip::tcp::no_delay before;
  boost::beast::get_lowest_layer(ws).socket().get_option(before);
  EXPECT_FALSE(before.value());  // the kernel's default: Nagle on
  ConfigureStream(ws, Limits{}, "");
  net::ip::tcp::no_delay after;
  boost::beast::get_lowest_layer(ws).socket().get_option(after);
  EXPECT_TRUE(after.value());
}

TEST(WsProtocol, ClientMessagesWithoutSockets) {
  using namespace ws_protocol;
  const Rates cur;
  RateBudget any;  // no limit
  auto o = HandleClientMessage(R"({"type":"subscribe","sample_hz":250,"frame_hz":20})", false, cur, any, 0);
  ASSERT_TRUE(o.subscribe);
  EXPECT_EQ(o.subscribe->sample_hz, 250);
  EXPECT_EQ(o.subscribe->frame_hz, 20);
  EXPECT_FALSE(HandleClientMessage(R"({"type":"subscribe","sample_hz":1e6})", false, cur, any, 0).subscribe);
  EXPECT_NE(HandleClientMessage(R"({"type":"operator","f_h":1})", false, cur, any, 0).reply.find("401"), std::string::npos);
  EXPECT_EQ(HandleClientMessage(R"({"type":"operator","f_h":2.5})", true, cur, any, 0).live_force, 2.5);
  EXPECT_FALSE(HandleClientMessage(R"({"type":"operator","f_h":1e9})", true, cur, any, 0).live_force);
  for (const char* bad : {"", "[]", "{", "null", R"({"type":7})", R"({"type":"nope"})", R"({"type":"subscribe","x":1})"}) {
    const auto r = HandleClientMessage(bad, true, cur, any, 0);
    EXPECT_FALSE(r.subscribe || r.live_force) << bad;
    EXPECT_NE(r.reply.find("\"error\""), std::string::npos) << bad;
  }
}

TEST(WsProtocol, SubscriptionsBeyondTheBudgetAreRefusedAndChangeNothing) {
  using namespace ws_protocol;
  const Rates cur;
  RateBudget budget(5);  // 5 per second, a burst of 5
  const std::string sub = R"({"type":"subscribe","sample_hz":250})";
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(HandleClientMessage(sub, false, cur, budget, 0).subscribe) << i;
  const auto refused = HandleClientMessage(sub, false, cur, budget, 0);
  EXPECT_FALSE(refused.subscribe);
  EXPECT_NE(refused.reply.find("\"status\":429"), std::string::npos) << refused.reply;
  EXPECT_NE(refused.reply.find("at most 5 subscriptions per second"), std::string::npos) << refused.reply;
  // Operator input is not a subscription: the budget does not apply to it.
  EXPECT_EQ(HandleClientMessage(R"({"type":"operator","f_h":1})", true, cur, budget, 0).live_force, 1);
  // 0.25 s later one more (5/s), not two; seconds later a full burst again, not more.
  EXPECT_TRUE(HandleClientMessage(sub, false, cur, budget, 250'000'000).subscribe);
  EXPECT_FALSE(HandleClientMessage(sub, false, cur, budget, 250'000'000).subscribe);
  int granted = 0;
  for (int i = 0; i < 20; ++i) granted += HandleClientMessage(sub, false, cur, budget, 5'000'000'000).subscribe ? 1 : 0;
  EXPECT_EQ(granted, 5);
  // An invalid one is answered as invalid (422), whatever the budget.
  EXPECT_NE(HandleClientMessage(R"({"type":"subscribe","sample_hz":1e6})", false, cur, budget, 5'000'000'000)
                .reply.find("\"status\":422"),
            std::string::npos);
}

}  // namespace
}  // namespace haptics::server
