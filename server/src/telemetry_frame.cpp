#include "telemetry_frame.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

namespace haptics::server {

namespace {

void AppendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

// ["t","x_m",...]: derived from the core's list, so new telemetry fields appear by themselves.
const std::string& FieldsJson() {
  static const std::string s = [] {
    std::string f = "[";
    for (std::size_t i = 0; i < kTelemetryFields.size(); ++i) f += (i ? ",\"" : "\"") + std::string(kTelemetryFields[i]) + "\"";
    return f + "]";
  }();
  return s;
}

// Little-endian stores at `p`, whatever the host's byte order.
template <typename T>
char* PutLe(char* p, T v) {
  static_assert(std::is_integral_v<T>);
  using U = std::make_unsigned_t<T>;
  auto u = static_cast<U>(v);
  for (std::size_t i = 0; i < sizeof(T); ++i, u = static_cast<U>(u >> 8)) *p++ = static_cast<char>(u & 0xFF);
  return p;
}

}  // namespace

std::string_view FormatName(TelemetryFormat f) {
  switch (f) {
    case TelemetryFormat::kBinary64: return "binary64";
    case TelemetryFormat::kBinary32: return "binary32";
    case TelemetryFormat::kJson: break;
  }
  return "json";
}

std::optional<TelemetryFormat> ParseFormat(std::string_view name) {
  for (const auto f : {TelemetryFormat::kJson, TelemetryFormat::kBinary32, TelemetryFormat::kBinary64}) {
    if (name == FormatName(f)) return f;
  }
  return std::nullopt;
}

std::string_view FormatNames() { return "json, binary32, binary64"; }

std::uint32_t TelemetryFieldListId() {
  static const std::uint32_t id = [] {
    std::uint32_t h = 2166136261u;
    const auto mix = [&h](std::string_view s) {
      for (const unsigned char c : s) h = (h ^ c) * 16777619u;
    };
    for (const auto& f : kTelemetryFieldInfo) {
      mix(f.name);
      mix(" ");
      mix(f.unit);
      mix("\n");
    }
    return h;
  }();
  return id;
}

std::string HelloFrame(std::string_view experiment, TelemetryFormat format) {
  nlohmann::json fields = nlohmann::json::array();
  for (const auto& f : kTelemetryFieldInfo) {
    fields.push_back({{"name", f.name}, {"unit", f.unit}, {"description", f.description}});
  }
  const std::uint32_t id = TelemetryFieldListId();
  return nlohmann::json{{"type", "hello"},
                        {"experiment", experiment},
                        {"format", FormatName(format)},
                        {"value_bytes", format == TelemetryFormat::kBinary32 ? 4 : 8},
                        {"field_list", id},
                        {"field_lists", {{std::to_string(id), std::move(fields)}}}}
      .dump();
}

std::size_t BinaryHeaderBytes(std::size_t id_bytes) { return (kBinaryFixedHeader + id_bytes + 7) / 8 * 8; }

void TelemetryFrameBuilder::Add(const TelemetryRecord& r, std::int64_t mono_ns) {
  if (rows_ == 0) first_ns_ = mono_ns, t0_ = r.t;
  last_ns_ = mono_ns;
  const TelemetryValues v = ToValues(r);
  if (binary()) {
    values_.push_back(v);
  } else {
    json_rows_ += rows_ ? ",[" : "[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) json_rows_ += ',';
      AppendNumber(json_rows_, v[i]);
    }
    json_rows_ += ']';
  }
  ++rows_;
}

std::string TelemetryFrameBuilder::Take(std::string_view experiment, long long seq) {
  std::string f;
  if (!binary()) {
    f.reserve(json_rows_.size() + experiment.size() + FieldsJson().size() + 128);
    f += "{\"type\":\"telemetry\",\"experiment\":\"";
    f += experiment;
    f += "\",\"seq\":" + std::to_string(seq) + ",\"mono_ns\":[" + std::to_string(first_ns_) + "," +
         std::to_string(last_ns_) + "],\"fields\":" + FieldsJson() + ",\"rows\":[";
    f += json_rows_;
    f += "]}";
    json_rows_.clear();
  } else {
    const bool f32 = format_ == TelemetryFormat::kBinary32;
    const std::size_t value_bytes = f32 ? 4 : 8, fields = kTelemetryFields.size(), n = values_.size();
    const std::size_t id_bytes = std::min<std::size_t>(experiment.size(), 0xFFFF);
    const std::size_t header = BinaryHeaderBytes(id_bytes);
    f.assign(header + fields * n * value_bytes, '\0');
    char* p = f.data();
    std::memcpy(p, kBinaryMagic, 4);
    p += 4;
    *p++ = static_cast<char>(kBinaryVersion);
    *p++ = static_cast<char>(value_bytes);
    p = PutLe(p, static_cast<std::uint16_t>(header));
    p = PutLe(p, TelemetryFieldListId());
    p = PutLe(p, static_cast<std::uint32_t>(n));
    p = PutLe(p, static_cast<std::uint64_t>(seq));
    p = PutLe(p, first_ns_);
    p = PutLe(p, last_ns_);
    p = PutLe(p, std::bit_cast<std::uint64_t>(t0_));
    p = PutLe(p, static_cast<std::uint16_t>(id_bytes));
    std::memcpy(p, experiment.data(), id_bytes);
    // Values, column-major: field c's n values, then field c + 1's (Float32: t − t0 in column t).
    static_assert(kTelemetryFields[0] == "t");
    p = f.data() + header;
    for (std::size_t c = 0; c < fields; ++c) {
      for (std::size_t i = 0; i < n; ++i) {
        const double v = values_[i][c];
        p = f32 ? PutLe(p, std::bit_cast<std::uint32_t>(static_cast<float>(c == 0 ? v - t0_ : v)))
                : PutLe(p, std::bit_cast<std::uint64_t>(v));
      }
    }
    values_.clear();
  }
  rows_ = 0;
  return f;
}

}  // namespace haptics::server
