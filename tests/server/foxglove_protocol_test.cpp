// The Foxglove WebSocket protocol handler without sockets: encoders byte by byte,
// every client op, the token, validation through the core's real loaders (as PATCH
// does), parameter updates, and a seeded stream of hostile messages.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "foxglove_protocol.h"
#include "haptics/check.h"
#include "haptics/config.h"
#include "haptics/telemetry.h"

namespace {

using haptics::server::foxglove::Backend;
using haptics::server::foxglove::Channel;
using haptics::server::foxglove::HandleClientMessage;
using haptics::server::foxglove::PatchError;
using haptics::server::foxglove::Reply;
using haptics::server::foxglove::SessionState;
using nlohmann::json;
namespace fg = haptics::server::foxglove;

// Two experiments; PATCH validated by the core's loaders, applied only when all pass.
class FakeBackend : public Backend {
 public:
  FakeBackend() {
    for (const char* id : {"e1", "e2"}) {
      sections[id] = {{"environment", {{"type", "kelvin_voigt"}, {"k", 6000.0}, {"b", 10.0}}},
                      {"operator", {{"profile", {{"type", "live"}, {"initial", 0.0}}}}},
                      {"estimator", {{"smnn", {{"alpha", 2.8}, {"neurons", 12}}}}}};
    }
  }
  std::vector<Channel> Channels() override {
    std::vector<Channel> out;
    std::uint32_t id = 1;
    for (const auto& [name, s] : sections.items()) {
      out.push_back({id++, name, Channel::Kind::kTelemetry});
      out.push_back({id++, name, Channel::Kind::kStatus});
    }
    return out;
  }
  std::string SetLiveForce(const std::string& experiment, double f_h) override {
    forces.emplace_back(experiment, f_h);
    return "";
  }
  json ParameterSections() override { return sections; }
  std::optional<PatchError> Patch(const std::string& experiment, const json& body) override {
    ++patches;
    try {
      if (body.contains("environment")) haptics::LoadEnvironment(body["environment"]);
      if (body.contains("operator")) haptics::LoadOperator(body["operator"]);
      if (body.contains("estimator")) {
        if (!body["estimator"].is_object()) throw haptics::ParamError("estimator", "expected an object");
        if (body["estimator"].contains("smnn")) haptics::LoadSmnnParams(body["estimator"]["smnn"]);
      }
    } catch (const haptics::ParamError& e) {
      return PatchError{e.path(), e.what()};
    }
    for (const auto& [k, v] : body.items()) sections[experiment][k] = v;
    return std::nullopt;
  }
  json sections = json::object();
  std::vector<std::pair<std::string, double>> forces;
  int patches = 0;
};

Reply Text(SessionState& s, FakeBackend& b, const json& m) { return HandleClientMessage(s, m.dump(), false, b, 0); }

// The one status error of a reply, or "" if the reply is not exactly that.
std::string OnlyError(const Reply& r) {
  if (r.frames.size() != 1 || r.frames[0].binary) return "";
  const json j = json::parse(r.frames[0].bytes);
  if (j["op"] != "status" || j["level"] != 2) return "";
  return j["message"].get<std::string>();
}

json ParamMap(const json& parameterValues) {
  json m = json::object();
  for (const json& p : parameterValues["parameters"]) m[p["name"].get<std::string>()] = p.value("value", json());
  return m;
}

TEST(FoxgloveProtocol, ServerInfoAndAdvertise) {
  const json info = json::parse(fg::ServerInfo("haptic-server", "s1", false));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], json({"clientPublish", "parameters", "parametersSubscribe", "time"}));
  EXPECT_EQ(info["supportedEncodings"], json({"json"}));
  EXPECT_EQ(info["sessionId"], "s1");

  const json ad = json::parse(fg::Advertise({{7, "e1", Channel::Kind::kTelemetry}, {8, "e1", Channel::Kind::kStatus}}));
  ASSERT_EQ(ad["channels"].size(), 2u);
  const json& t = ad["channels"][0];
  EXPECT_EQ(t["id"], 7);
  EXPECT_EQ(t["topic"], "/experiments/e1/telemetry");
  EXPECT_EQ(t["encoding"], "json");
  EXPECT_EQ(t["schemaEncoding"], "jsonschema");
  const json schema = json::parse(t["schema"].get<std::string>());
  for (const auto& f : haptics::kTelemetryFieldInfo) {
    EXPECT_EQ(schema["properties"][std::string(f.name)]["description"],
              std::string(f.description) + " [" + std::string(f.unit) + "]");
  }
  EXPECT_EQ(ad["channels"][1]["topic"], "/experiments/e1/status");
  EXPECT_FALSE(json::parse(ad["channels"][1]["schema"].get<std::string>(), nullptr, false).is_discarded());
  EXPECT_EQ(json::parse(fg::Unadvertise({7, 8})), json({{"op", "unadvertise"}, {"channelIds", {7, 8}}}));
}

TEST(FoxgloveProtocol, BinaryLayouts) {
  const std::string m = fg::MessageData(0x01020304u, 0x1122334455667788ull, "{}");
  const unsigned char want[] = {0x01, 0x04, 0x03, 0x02, 0x01, 0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11, '{', '}'};
  ASSERT_EQ(m.size(), sizeof want);
  EXPECT_EQ(std::memcmp(m.data(), want, sizeof want), 0);
  const std::string t = fg::Time(1000000000ull);
  const unsigned char want_t[] = {0x02, 0x00, 0xCA, 0x9A, 0x3B, 0, 0, 0, 0};
  ASSERT_EQ(t.size(), sizeof want_t);
  EXPECT_EQ(std::memcmp(t.data(), want_t, sizeof want_t), 0);
}

TEST(FoxgloveProtocol, SubscribeAndUnsubscribe) {
  FakeBackend b;
  SessionState s;
  s.default_sample_hz = 500;
  Reply r = Text(s, b, {{"op", "subscribe"}, {"subscriptions", {{{"id", 0}, {"channelId", 1}}, {{"id", 5}, {"channelId", 3}, {"sampleHz", 50}}}}});
  EXPECT_TRUE(r.frames.empty());
  EXPECT_TRUE(r.subscriptions_changed);
  ASSERT_EQ(s.subscriptions.size(), 2u);
  EXPECT_EQ(s.subscriptions.at(0).channel, 1u);
  EXPECT_EQ(s.subscriptions.at(0).sample_hz, 500);
  EXPECT_EQ(s.subscriptions.at(5).sample_hz, 50);

  EXPECT_NE(OnlyError(Text(s, b, {{"op", "subscribe"}, {"subscriptions", {{{"id", 9}, {"channelId", 99}}}}})).find("unknown channel 99"), std::string::npos);
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "subscribe"}, {"subscriptions", {{{"id", 0}, {"channelId", 2}}}}})).find("in use"), std::string::npos);
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "subscribe"}, {"subscriptions", {{{"id", 9}, {"channelId", 1}}}}})).find("already subscribed"), std::string::npos);
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "subscribe"}, {"subscriptions", {{{"id", 9}, {"channelId", 2}, {"sampleHz", 0}}}}})).find("sampleHz"), std::string::npos);
  for (const json& bad : {json(-1), json(4294967296.0), json(1.5), json("1"), json(4294967296LL)}) {
    EXPECT_NE(OnlyError(Text(s, b, {{"op", "subscribe"}, {"subscriptions", {{{"id", bad}, {"channelId", 2}}}}})), "") << bad;
  }
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "subscribe"}, {"subscriptions", 3}})), "");
  EXPECT_EQ(s.subscriptions.size(), 2u);  // none of the bad ones changed anything

  r = Text(s, b, {{"op", "unsubscribe"}, {"subscriptionIds", {0}}});
  EXPECT_TRUE(r.frames.empty());
  EXPECT_TRUE(r.subscriptions_changed);
  EXPECT_EQ(s.subscriptions.count(0), 0u);
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "unsubscribe"}, {"subscriptionIds", {0}}})).find("unknown subscription 0"), std::string::npos);
}

TEST(FoxgloveProtocol, SubscriptionChangesBeyondTheBudgetAreRefusedAndChangeNothing) {
  FakeBackend b;
  SessionState s;
  s.subscription_changes = haptics::server::RateBudget(4);  // 4 per second, a burst of 4
  const json sub = {{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 1}}}}};
  const json unsub = {{"op", "unsubscribe"}, {"subscriptionIds", {1}}};
  const auto at = [&](const json& m, std::int64_t now_ns) { return HandleClientMessage(s, m.dump(), false, b, now_ns); };
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(at(sub, 0).subscriptions_changed);
    EXPECT_TRUE(at(unsub, 0).subscriptions_changed);
  }
  const Reply refused = at(sub, 0);
  EXPECT_FALSE(refused.subscriptions_changed);
  EXPECT_NE(OnlyError(refused).find("subscribe: at most 4 subscription changes per second"), std::string::npos);
  EXPECT_TRUE(s.subscriptions.empty());
  const json params = {{"op", "subscribeParameterUpdates"}, {"parameterNames", {"/experiments/e1/environment.k"}}};
  EXPECT_NE(OnlyError(at(params, 0)).find("at most 4"), std::string::npos);
  EXPECT_TRUE(s.parameter_subscriptions.empty());
  // Other messages are not subscription changes.
  const Reply got = at({{"op", "getParameters"}, {"parameterNames", json::array()}, {"id", "g"}}, 0);
  ASSERT_EQ(got.frames.size(), 1u);
  EXPECT_EQ(json::parse(got.frames[0].bytes)["op"], "parameterValues");
  // A quarter second later: one more (4/s), not two.
  EXPECT_TRUE(at(sub, 250'000'000).subscriptions_changed);
  EXPECT_NE(OnlyError(at(unsub, 250'000'000)), "");
  EXPECT_EQ(s.subscriptions.size(), 1u);
}

TEST(FoxgloveProtocol, GarbageGetsStatusErrorsThenAClose) {
  FakeBackend b;
  SessionState s;
  const std::vector<std::pair<std::string, bool>> garbage = {
      {"{not json", false},
      {"[1,2]", false},
      {"{\"op\": 7}", false},
      {"{\"nop\": \"subscribe\"}", false},
      {"{\"op\": \"launch\"}", false},
      {"{\"op\": \"fetchAsset\", \"uri\": \"x\", \"requestId\": 1}", false},
      {"", true},
      {std::string("\x07\x00\x00\x00\x00", 5), true},
      {std::string("\x01\x00\x00", 3), true},
      {std::string("\x01\x05\x00\x00\x00{}", 7), true},  // unknown client channel
      {std::string("\x02\x00\x00\x00\x00", 5), true},    // service call
  };
  for (const auto& [m, binary] : garbage) {
    const Reply r = HandleClientMessage(s, m, binary, b, 0);
    EXPECT_NE(OnlyError(r), "") << "message " << json(m).dump();
    EXPECT_TRUE(r.close_reason.empty());
  }
  EXPECT_TRUE(s.subscriptions.empty());
  EXPECT_TRUE(b.forces.empty());
  Reply last;
  for (int i = static_cast<int>(garbage.size()); i < fg::kMaxProtocolErrors; ++i) last = HandleClientMessage(s, "x", false, b, 0);
  EXPECT_EQ(last.close_reason, "too many protocol errors");
}

TEST(FoxgloveProtocol, ClientPublishSetsTheLiveForceWithTheToken) {
  FakeBackend b;
  SessionState s;
  const json ad = {{"op", "advertise"}, {"channels", {{{"id", 1}, {"topic", "/experiments/e1/operator"}, {"encoding", "json"}, {"schemaName", "F"}}}}};
  EXPECT_NE(OnlyError(Text(s, b, ad)).find("needs the token"), std::string::npos);
  EXPECT_TRUE(s.client_channels.empty());

  s.may_operate = true;
  EXPECT_TRUE(Text(s, b, ad).frames.empty());
  EXPECT_EQ(s.client_channels.at(1), "e1");
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "advertise"}, {"channels", {{{"id", 2}, {"topic", "/experiments/nope/operator"}, {"encoding", "json"}}}}})), "");
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "advertise"}, {"channels", {{{"id", 2}, {"topic", "/experiments/e1/operator"}, {"encoding", "cdr"}}}}})), "");
  EXPECT_NE(OnlyError(Text(s, b, ad)).find("in use"), std::string::npos);

  auto publish = [&](std::uint32_t channel, const std::string& payload) {
    std::string m(1, '\x01');
    for (int i = 0; i < 4; ++i) m.push_back(static_cast<char>((channel >> (8 * i)) & 0xFF));
    return HandleClientMessage(s, m + payload, true, b, 0);
  };
  EXPECT_TRUE(publish(1, "{\"f_h\": 3.5}").frames.empty());
  ASSERT_EQ(b.forces.size(), 1u);
  EXPECT_EQ(b.forces[0], std::make_pair(std::string("e1"), 3.5));
  for (const char* bad : {"{\"f_h\": 1e4}", "{\"f_h\": \"3\"}", "{}", "3.5", "{\"f_h\": 1e999}", "\xff"}) {
    EXPECT_NE(OnlyError(publish(1, bad)), "") << bad;
  }
  EXPECT_EQ(b.forces.size(), 1u);
  EXPECT_TRUE(Text(s, b, {{"op", "unadvertise"}, {"channelIds", {1}}}).frames.empty());
  EXPECT_NE(OnlyError(publish(1, "{\"f_h\": 1}")).find("unknown client channel 1"), std::string::npos);
}

TEST(FoxgloveProtocol, GetParameters) {
  FakeBackend b;
  SessionState s;
  Reply r = Text(s, b, {{"op", "getParameters"}, {"parameterNames", json::array()}, {"id", "q1"}});
  ASSERT_EQ(r.frames.size(), 1u);
  json v = json::parse(r.frames[0].bytes);
  EXPECT_EQ(v["op"], "parameterValues");
  EXPECT_EQ(v["id"], "q1");
  const json all = ParamMap(v);
  EXPECT_EQ(all["/experiments/e1/environment.k"], 6000.0);
  EXPECT_EQ(all["/experiments/e2/operator.profile.type"], "live");
  EXPECT_EQ(all["/experiments/e1/estimator.smnn.neurons"], 12);
  EXPECT_EQ(all.size(), 2u * 7);
  for (const json& p : v["parameters"]) {
    if (p["name"] == "/experiments/e1/environment.k") {
      EXPECT_EQ(p["type"], "float64");
    }
    if (p["name"] == "/experiments/e1/estimator.smnn.neurons") {
      EXPECT_FALSE(p.contains("type"));
    }
  }

  r = Text(s, b, {{"op", "getParameters"}, {"parameterNames", {"/experiments/e1/environment", "/experiments/e1/environment.zz", "k"}}});
  ASSERT_EQ(r.frames.size(), 2u);
  const json warn = json::parse(r.frames[0].bytes);
  EXPECT_EQ(warn["level"], 1);
  EXPECT_NE(warn["message"].get<std::string>().find("/experiments/e1/environment.zz"), std::string::npos);
  v = json::parse(r.frames[1].bytes);
  EXPECT_FALSE(v.contains("id"));
  EXPECT_EQ(ParamMap(v), json({{"/experiments/e1/environment", b.sections["e1"]["environment"]}}));
  EXPECT_NE(OnlyError(Text(s, b, {{"op", "getParameters"}, {"parameterNames", {1}}})), "");
}

TEST(FoxgloveProtocol, SetParametersValidatesLikePatchAndChangesNothingOnError) {
  FakeBackend b;
  SessionState s;
  const json set_k = {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.k"}, {"value", 8000}}}}, {"id", "s1"}};
  EXPECT_NE(OnlyError(Text(s, b, set_k)).find("needs the token"), std::string::npos);
  EXPECT_EQ(b.patches, 0);

  s.may_operate = true;
  Reply r = Text(s, b, set_k);
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(ParamMap(json::parse(r.frames[0].bytes)), json({{"/experiments/e1/environment.k", 8000}}));
  EXPECT_EQ(b.sections["e1"]["environment"]["k"], 8000);
  EXPECT_EQ(b.sections["e1"]["environment"]["b"], 10.0);  // the rest of the section is kept

  const json before = b.sections;
  const json bad_k = {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.k"}, {"value", -5}}}}, {"id", "s2"}};
  r = Text(s, b, bad_k);
  ASSERT_EQ(r.frames.size(), 2u);
  const json error = json::parse(r.frames[0].bytes);
  EXPECT_EQ(error["level"], 2);
  const std::string message = error["message"].get<std::string>();
  EXPECT_NE(message.find("/experiments/e1/environment.k"), std::string::npos) << message;
  EXPECT_NE(message.find("nothing changed"), std::string::npos) << message;
  EXPECT_EQ(ParamMap(json::parse(r.frames[1].bytes)), json({{"/experiments/e1/environment.k", 8000}}));  // current value
  EXPECT_EQ(b.sections, before);

  // Other rejections: an unknown key (named by the loader), a wrong type, two experiments,
  // unknown names, a byte array, a non-array.
  const std::vector<json> rejected = {
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.kk"}, {"value", 1}}}}},
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/estimator.smnn.alpha"}, {"value", "fast"}}}}},
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.k"}, {"value", 1}}, {{"name", "/experiments/e2/environment.k"}, {"value", 1}}}}},
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e9/environment.k"}, {"value", 1}}}}},
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/plant.mass"}, {"value", 1}}}}},
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.k.x"}, {"value", 1}}}}},
      {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.k"}, {"value", "QQ=="}, {"type", "byte_array"}}}}},
      {{"op", "setParameters"}, {"parameters", "k=1"}},
  };
  for (const json& m : rejected) {
    EXPECT_NE(OnlyError(Text(s, b, m)), "") << m.dump();
    EXPECT_EQ(b.sections, before) << m.dump();
  }
  EXPECT_NE(OnlyError(Text(s, b, rejected[0])).find("environment.kk"), std::string::npos);

  // A whole section: a type change.
  r = Text(s, b, {{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e2/environment"}, {"value", {{"type", "preset"}, {"name", "steel"}}}}}}});
  EXPECT_TRUE(r.frames.empty());
  EXPECT_EQ(b.sections["e2"]["environment"]["name"], "steel");
}

TEST(FoxgloveProtocol, ParameterUpdatesFollowChanges) {
  FakeBackend b;
  SessionState s;
  EXPECT_TRUE(Text(s, b, {{"op", "subscribeParameterUpdates"}, {"parameterNames", {"/experiments/e1/environment.k", "/experiments/e2/operator.profile.type"}}}).frames.empty());
  EXPECT_FALSE(fg::ParameterUpdates(s, b.sections));  // nothing changed yet
  b.sections["e1"]["environment"]["k"] = 7000.0;
  auto f = fg::ParameterUpdates(s, b.sections);
  ASSERT_TRUE(f);
  EXPECT_EQ(ParamMap(json::parse(f->bytes)), json({{"/experiments/e1/environment.k", 7000.0}}));
  EXPECT_FALSE(fg::ParameterUpdates(s, b.sections));
  b.sections.erase("e2");  // the experiment is deleted: its parameter is sent without a value
  f = fg::ParameterUpdates(s, b.sections);
  ASSERT_TRUE(f);
  const json gone = json::parse(f->bytes)["parameters"][0];
  EXPECT_EQ(gone["name"], "/experiments/e2/operator.profile.type");
  EXPECT_FALSE(gone.contains("value"));
  Text(s, b, {{"op", "unsubscribeParameterUpdates"}, {"parameterNames", json::array()}});
  EXPECT_TRUE(s.parameter_subscriptions.empty());
  Text(s, b, {{"op", "subscribeParameterUpdates"}, {"parameterNames", json::array()}});  // all known
  EXPECT_EQ(s.parameter_subscriptions.size(), 7u);
}

// Seeded hostile input: random bytes, truncated and bit-flipped valid messages. The
// handler never throws, answers only with status or parameterValues text frames, and
// keeps every bound.
TEST(FoxgloveProtocol, RandomizedHostileMessages) {
  FakeBackend b;
  SessionState s;
  s.may_operate = true;
  s.max_subscriptions = 8;
  const std::vector<std::string> seeds = {
      json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", 1}}}}}.dump(),
      json{{"op", "unsubscribe"}, {"subscriptionIds", {1}}}.dump(),
      json{{"op", "advertise"}, {"channels", {{{"id", 1}, {"topic", "/experiments/e1/operator"}, {"encoding", "json"}}}}}.dump(),
      json{{"op", "setParameters"}, {"parameters", {{{"name", "/experiments/e1/environment.k"}, {"value", 9000}}}}}.dump(),
      json{{"op", "getParameters"}, {"parameterNames", {"/experiments/e1/environment.k"}}}.dump(),
      json{{"op", "subscribeParameterUpdates"}, {"parameterNames", json::array()}}.dump(),
      std::string("\x01\x01\x00\x00\x00{\"f_h\":2}", 14),
  };
  std::mt19937 rng(12345);
  for (int i = 0; i < 20000; ++i) {
    std::string m = seeds[rng() % seeds.size()];
    switch (rng() % 4) {
      case 0: m.resize(rng() % (m.size() + 1)); break;
      case 1: for (int k = 0; k < 3; ++k) m[rng() % m.size()] ^= static_cast<char>(1u << (rng() % 8)); break;
      case 2: m = std::string(rng() % 64, '\0'); for (char& c : m) c = static_cast<char>(rng()); break;
      default: break;
    }
    s.errors = 0;  // keep the connection open to test every path
    Reply r;
    ASSERT_NO_THROW(r = HandleClientMessage(s, m, rng() % 2 == 0, b, 0));
    for (const auto& f : r.frames) {
      ASSERT_FALSE(f.binary);
      const json j = json::parse(f.bytes, nullptr, false);
      ASSERT_FALSE(j.is_discarded());
      ASSERT_TRUE(j["op"] == "status" || j["op"] == "parameterValues") << f.bytes;
    }
    ASSERT_LE(s.subscriptions.size(), s.max_subscriptions);
    ASSERT_LE(s.client_channels.size(), s.max_client_channels);
    for (const auto& [e, f] : b.forces) ASSERT_LE(std::abs(f), fg::kMaxLiveForce);
  }
}

}  // namespace
