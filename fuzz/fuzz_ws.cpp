// libFuzzer harness: the Foxglove WebSocket client-message handler
// (HandleClientMessage), text and binary, against a backend that validates PATCH with
// the core's loaders. One session lives across inputs, as a connection does across
// messages; it is reset when the handler asks to close.
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "foxglove_protocol.h"
#include "haptics/config.h"

namespace fg = haptics::server::foxglove;
using nlohmann::json;

namespace {

class Backend final : public fg::Backend {
 public:
  Backend() {
    for (const char* id : {"e1", "e2"}) {
      sections_[id] = {{"environment", {{"type", "kelvin_voigt"}, {"k", 6000.0}, {"b", 10.0}}},
                       {"operator", {{"profile", {{"type", "live"}, {"initial", 0.0}}}}},
                       {"estimator", {{"smnn", {{"alpha", 2.8}, {"neurons", 12}}}}}};
    }
  }
  std::vector<fg::Channel> Channels() override {
    std::vector<fg::Channel> out;
    std::uint32_t id = 1;
    for (const auto& [name, s] : sections_.items()) {
      out.push_back({id++, name, fg::Channel::Kind::kTelemetry});
      out.push_back({id++, name, fg::Channel::Kind::kStatus});
    }
    return out;
  }
  std::string SetLiveForce(const std::string&, double f_h) override {
    if (!(std::abs(f_h) <= fg::kMaxLiveForce)) std::abort();  // the handler must bound it
    return "";
  }
  json ParameterSections() override { return sections_; }
  std::optional<fg::PatchError> Patch(const std::string& experiment, const json& body) override {
    if (!sections_.contains(experiment)) return fg::PatchError{"id", "no such experiment"};
    try {
      haptics::ObjectReader r(body, "");
      if (r.Has("environment")) haptics::LoadEnvironment(r.Object("environment"));
      if (r.Has("operator")) haptics::LoadOperator(r.Object("operator"));
      if (r.Has("estimator")) haptics::LoadEstimator(r.Object("estimator"));
      r.RejectUnknown();
    } catch (const haptics::ParamError& e) {
      return fg::PatchError{e.path(), e.what()};
    }
    // Accepted values are kept only when small, so the state stays bounded.
    if (body.dump().size() < 4096) {
      for (const auto& [k, v] : body.items()) sections_[experiment][k] = v;
    }
    return std::nullopt;
  }

 private:
  json sections_ = json::object();
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Backend backend;
  static fg::SessionState state = [] {
    fg::SessionState s;
    s.subscription_changes = haptics::server::RateBudget(20);
    return s;
  }();
  static std::int64_t now_ns = 0;
  if (size == 0) return 0;
  // First byte: text or binary, whether this client holds the token, and whether a
  // second passes before this message (else a millisecond: the subscription budget).
  state.may_operate = (data[0] & 2) != 0;
  now_ns += (data[0] & 4) != 0 ? 1'000'000'000 : 1'000'000;
  const std::string_view message(reinterpret_cast<const char*>(data) + 1, size - 1);
  const fg::Reply reply = fg::HandleClientMessage(state, message, (data[0] & 1) != 0, backend, now_ns);
  if (!reply.close_reason.empty()) {
    state = fg::SessionState{};
    state.subscription_changes = haptics::server::RateBudget(20);
  }
  return 0;
}
