// Telemetry frames without sockets: the binary layout byte by byte, the JSON form, the
// format negotiation of the upgrade, and no allocation per row once warm.
#include "telemetry_frame.h"

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <new>
#include <nlohmann/json.hpp>

#include "openapi.h"
#include "problem.h"
#include "ws_protocol.h"

// Counts allocations on this thread while `counting` is set (replaces the global operator
// new and delete, malloc-based; GCC cannot see that the pair matches). Not under TSan,
// whose runtime defines them itself (scripts/sanitize.sh tsan).
#if defined(__SANITIZE_THREAD__)
#define HAPTICS_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define HAPTICS_TSAN 1
#endif
#endif
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
thread_local bool counting = false;
thread_local long allocations = 0;
}  // namespace
#ifndef HAPTICS_TSAN
void* operator new(std::size_t n) {
  if (counting) ++allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace haptics::server {
namespace {

template <typename T>
T Le(const std::string& f, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(f[at + i])) << (8 * i);
  if constexpr (std::is_same_v<T, double>) return std::bit_cast<double>(v);
  else if constexpr (std::is_same_v<T, float>) return std::bit_cast<float>(static_cast<std::uint32_t>(v));
  else return static_cast<T>(v);
}

// Record i: field c holds 1000 · i + c + 0.1 (t = 12345.678 + 1e-3 · i: a long run).
TelemetryRecord Row(int i) {
  TelemetryRecord r;
  auto* v = reinterpret_cast<double*>(&r);
  for (std::size_t c = 0; c < kTelemetryFields.size(); ++c) v[c] = 1000.0 * i + static_cast<double>(c) + 0.1;
  r.t = 12345.678 + 1e-3 * i;
  return r;
}

TEST(TelemetryFrame, LayoutIsContiguous) {
  int at = 0;
  for (const auto& f : kBinaryHeaderLayout) {
    EXPECT_EQ(f.offset, at) << f.name;
    at += f.size;
  }
  EXPECT_EQ(kBinaryHeaderLayout.back().offset, static_cast<int>(kBinaryFixedHeader));
  EXPECT_EQ(BinaryHeaderBytes(0), 56u);
  EXPECT_EQ(BinaryHeaderBytes(6), 56u);
  EXPECT_EQ(BinaryHeaderBytes(7), 64u);
  EXPECT_EQ(BinaryHeaderBytes(64), 120u);
}

TEST(TelemetryFrame, BinaryBytesAtTheDocumentedOffsets) {
  for (const auto format : {TelemetryFormat::kBinary64, TelemetryFormat::kBinary32}) {
    const bool f32 = format == TelemetryFormat::kBinary32;
    TelemetryFrameBuilder b(format);
    const int n = 5;
    for (int i = 0; i < n; ++i) b.Add(Row(i), 1000 + i);
    const std::string id = "exp-7";
    const std::string f = b.Take(id, 42);
    const std::size_t fields = kTelemetryFields.size(), vb = f32 ? 4 : 8, h = 56;
    ASSERT_EQ(f.size(), h + fields * n * vb);
    EXPECT_EQ(f.substr(0, 4), "HTEL");
    EXPECT_EQ(Le<std::uint8_t>(f, 4), 1);
    EXPECT_EQ(Le<std::uint8_t>(f, 5), vb);
    EXPECT_EQ(Le<std::uint16_t>(f, 6), h);
    EXPECT_EQ(Le<std::uint32_t>(f, 8), TelemetryFieldListId());
    EXPECT_EQ(Le<std::uint32_t>(f, 12), static_cast<std::uint32_t>(n));
    EXPECT_EQ(Le<std::uint64_t>(f, 16), 42u);
    EXPECT_EQ(Le<std::int64_t>(f, 24), 1000);
    EXPECT_EQ(Le<std::int64_t>(f, 32), 1004);
    EXPECT_EQ(Le<double>(f, 40), Row(0).t);
    EXPECT_EQ(Le<std::uint16_t>(f, 48), id.size());
    EXPECT_EQ(f.substr(50, id.size()), id);
    EXPECT_EQ(f.substr(50 + id.size(), h - 50 - id.size()), std::string(h - 50 - id.size(), '\0'));
    for (std::size_t c = 0; c < fields; ++c) {
      for (int i = 0; i < n; ++i) {
        const std::size_t at = h + (c * n + static_cast<std::size_t>(i)) * vb;
        const double want = ToValues(Row(i))[c];
        if (!f32) {
          EXPECT_EQ(Le<double>(f, at), want) << c << " " << i;
        } else if (c == 0) {
          EXPECT_EQ(Le<float>(f, at), static_cast<float>(want - Row(0).t));
          EXPECT_NEAR(Row(0).t + Le<float>(f, at), want, 1e-9);  // t0 + (t − t0): exact to < 1 ns here
        } else {
          EXPECT_EQ(Le<float>(f, at), static_cast<float>(want)) << c << " " << i;
        }
      }
    }
    EXPECT_EQ(b.rows(), 0);  // Take empties it
  }
}

TEST(TelemetryFrame, JsonFormHoldsTheSameDoubles) {
  TelemetryFrameBuilder b(TelemetryFormat::kJson);
  for (int i = 0; i < 3; ++i) b.Add(Row(i), 7 + i);
  const auto j = nlohmann::json::parse(b.Take("default", 3));
  EXPECT_EQ(j["type"], "telemetry");
  EXPECT_EQ(j["seq"], 3);
  EXPECT_EQ(j["mono_ns"], nlohmann::json::array({7, 9}));
  ASSERT_EQ(j["fields"].size(), kTelemetryFields.size());
  for (int i = 0; i < 3; ++i) {
    for (std::size_t c = 0; c < kTelemetryFields.size(); ++c) EXPECT_EQ(j["rows"][i][c].get<double>(), ToValues(Row(i))[c]);
  }
}

TEST(TelemetryFrame, AddingRowsAllocatesNothingOnceWarm) {
#ifdef HAPTICS_TSAN
  GTEST_SKIP() << "operator new is TSan's here: allocations are not counted";
#endif
  for (const auto format : {TelemetryFormat::kJson, TelemetryFormat::kBinary32, TelemetryFormat::kBinary64}) {
    TelemetryFrameBuilder b(format);
    for (int i = 0; i < 100; ++i) b.Add(Row(i), i);
    (void)b.Take("x", 0);
    counting = true;
    allocations = 0;
    for (int i = 0; i < 100; ++i) b.Add(Row(i), i);
    counting = false;
    EXPECT_EQ(allocations, 0) << FormatName(format);
    counting = true;
    allocations = 0;
    const std::string f = b.Take("x", 1);
    counting = false;
    EXPECT_LE(allocations, format == TelemetryFormat::kJson ? 8 : 1) << FormatName(format);  // the frame itself
  }
}

TEST(TelemetryFrame, HelloListsTheFieldsUnderTheirId) {
  const auto h = nlohmann::json::parse(HelloFrame("e1", TelemetryFormat::kBinary32));
  EXPECT_EQ(h["type"], "hello");
  EXPECT_EQ(h["format"], "binary32");
  EXPECT_EQ(h["value_bytes"], 4);
  EXPECT_EQ(h["field_list"], TelemetryFieldListId());
  const auto& list = h["field_lists"][std::to_string(TelemetryFieldListId())];
  ASSERT_EQ(list.size(), kTelemetryFieldInfo.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    EXPECT_EQ(list[i]["name"], kTelemetryFieldInfo[i].name);
    EXPECT_EQ(list[i]["unit"], kTelemetryFieldInfo[i].unit);
  }
}

TEST(TelemetryFrame, FormatNegotiation) {
  RouterOptions o;
  o.site.hosts = {"127.0.0.1"};
  o.site.port = 8080;
  HttpRequest up{"GET", "/api/v1/experiments/default/stream"};
  up.host = "127.0.0.1:8080";
  EXPECT_EQ(ws_protocol::CheckUpgrade(up, o).format, TelemetryFormat::kJson);
  for (const auto f : {TelemetryFormat::kJson, TelemetryFormat::kBinary32, TelemetryFormat::kBinary64}) {
    up.target = "/api/v1/experiments/default/stream?format=" + std::string(FormatName(f));
    EXPECT_EQ(ws_protocol::CheckUpgrade(up, o).format, f);
    EXPECT_EQ(ParseFormat(FormatName(f)), f);
  }
  for (const char* bad : {"", "xml", "BINARY32", "binary", "binary64%00", "%20json", "json%2Cbinary64", "%FF%FE"}) {
    up.target = std::string("/api/v1/experiments/default/stream?format=") + bad;
    try {
      ws_protocol::CheckUpgrade(up, o);
      ADD_FAILURE() << bad << " accepted";
    } catch (const HttpError& e) {
      EXPECT_EQ(e.status(), 422) << bad;
      EXPECT_EQ(e.field(), "format") << bad;
      EXPECT_NE(std::string(e.what()).find(FormatNames()), std::string::npos) << e.what();
      EXPECT_LT(std::string(e.what()).size(), 120u);
      EXPECT_GE(e.ToResponse().status, 400);  // its problem body serializes (not UTF-8 input included)
    }
  }
  up.target = "/api/v1/experiments/default/stream?format=" + std::string(10000, 'x');
  EXPECT_THROW(ws_protocol::CheckUpgrade(up, o), HttpError);
}

TEST(TelemetryFrame, OpenApiDocumentsTheFormatAndTheLayout) {
  const std::vector<Route> routes = {{"GET", "/api/v1/experiments/{id}/stream", "stream", nullptr, 101}};
  const auto doc = OpenApi(routes);
  const auto& op = doc["paths"]["/api/v1/experiments/{id}/stream"]["get"];
  bool has_format = false;
  for (const auto& p : op["parameters"]) {
    if (p["name"] == "format") {
      has_format = true;
      EXPECT_EQ(p["schema"]["enum"], nlohmann::json::array({"json", "binary32", "binary64"}));
    }
  }
  EXPECT_TRUE(has_format);
  const auto& header = op["x-binary-telemetry"]["header"];
  ASSERT_EQ(header.size(), kBinaryHeaderLayout.size());
  for (std::size_t i = 0; i < header.size(); ++i) EXPECT_EQ(header[i]["offset"], kBinaryHeaderLayout[i].offset);
  EXPECT_NE(op["description"].get<std::string>().find("| 40 | 8 | f64 | t0 |"), std::string::npos);
}

}  // namespace
}  // namespace haptics::server
