// Telemetry frames of the stream protocol, in the format the client chose at the
// upgrade (`?format=`): JSON text, or binary with Float32 or Float64 values.
//
// Binary frame (a WebSocket binary message): a header (kBinaryHeaderLayout below: magic,
// version, value size, header size, field-list id, rows R, seq, monotonic times of the
// first and last row, t0, the experiment id), padded with zeros to H bytes, a multiple
// of 8, so that a client can view the values in place (a Float64Array on the
// message's ArrayBuffer); then the values, column-major: field 0's R values, then
// field 1's, ... (the F fields of the field list, b bytes each). Every integer and
// value is little-endian.
//
// Size: H + F · R · b bytes. Float64 values are the run's doubles, bit for bit (the
// JSON form's numbers parse to the same doubles). Float32 rounds each value to the
// nearest float32 (about 7 significant digits), except that the t column holds t − t0,
// so that t = t0 + column keeps sub-microsecond resolution however long the run.
//
// The builder is the publisher's: rows are staged in a buffer that keeps its capacity
// across frames, so adding a row allocates only while that buffer grows to the largest
// frame so far; a binary frame is one allocation of its exact size.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "haptics/telemetry.h"

namespace haptics::server {

enum class TelemetryFormat { kJson, kBinary64, kBinary32 };

//! "json", "binary32", "binary64".
std::string_view FormatName(TelemetryFormat f);
//! The format named `name`, or nullopt.
std::optional<TelemetryFormat> ParseFormat(std::string_view name);
//! "json, binary32, binary64": the allowed values, for error messages and documentation.
std::string_view FormatNames();

//! Binary header constants (see the layout above).
inline constexpr char kBinaryMagic[4] = {'H', 'T', 'E', 'L'};
inline constexpr std::uint8_t kBinaryVersion = 1;
inline constexpr std::size_t kBinaryFixedHeader = 50;  //!< bytes before the experiment id (layout below)

//! The field-list id of kTelemetryFieldInfo: FNV-1a (32 bit) over "name unit\n" of each
//! field, so it changes whenever a field is added, removed, renamed, moved or re-united.
std::uint32_t TelemetryFieldListId();

//! {"type":"hello","experiment","format","value_bytes","field_list","field_lists":{"<id>":[{"name","unit","description"},...]}}:
//! the first message of every stream; `field_list` is the id the frames carry.
std::string HelloFrame(std::string_view experiment, TelemetryFormat format);

//! One line of the binary header's layout (above), as the README and OpenAPI show it.
struct BinaryHeaderField {
  int offset, size;  //!< [bytes]
  std::string_view type, name, meaning;
};
inline constexpr std::array<BinaryHeaderField, 12> kBinaryHeaderLayout = {{
    {0, 4, "bytes", "magic", "\"HTEL\""},
    {4, 1, "u8", "version", "1"},
    {5, 1, "u8", "value_bytes", "4 = Float32 (binary32), 8 = Float64 (binary64)"},
    {6, 2, "u16", "header_bytes", "H, offset of the first value, a multiple of 8"},
    {8, 4, "u32", "field_list", "field-list id (the hello message lists its fields)"},
    {12, 4, "u32", "rows", "R, rows in this frame"},
    {16, 8, "u64", "seq", "per client, +1 per telemetry frame (a gap: frames dropped)"},
    {24, 8, "i64", "first_mono_ns", "CLOCK_MONOTONIC of the first row's step [ns]"},
    {32, 8, "i64", "last_mono_ns", "CLOCK_MONOTONIC of the last row's step [ns]"},
    {40, 8, "f64", "t0", "simulated time t of the first row [s]"},
    {48, 2, "u16", "id_bytes", "L, length of the experiment id"},
    {50, -1, "bytes", "experiment", "the experiment id (L bytes, ASCII), then zeros up to H"},
}};

//! Header bytes H of a binary frame for an experiment id of `id_bytes` bytes.
std::size_t BinaryHeaderBytes(std::size_t id_bytes);

class TelemetryFrameBuilder {
 public:
  explicit TelemetryFrameBuilder(TelemetryFormat format = TelemetryFormat::kJson) : format_(format) {}
  TelemetryFormat format() const { return format_; }
  bool binary() const { return format_ != TelemetryFormat::kJson; }

  //! Adds one row; `mono_ns` is its step's CLOCK_MONOTONIC time.
  void Add(const TelemetryRecord& r, std::int64_t mono_ns);
  int rows() const { return rows_; }
  std::int64_t last_ns() const { return last_ns_; }  //!< CLOCK_MONOTONIC of the newest row's step [ns]
  //! The frame of the rows added since the last Take (then empties the builder).
  std::string Take(std::string_view experiment, long long seq);

 private:
  TelemetryFormat format_;
  int rows_ = 0;
  std::int64_t first_ns_ = 0, last_ns_ = 0;
  double t0_ = 0;  //!< t of the first row [s]
  std::string json_rows_;                 //!< JSON: "[…],[…]" (capacity kept)
  std::vector<TelemetryValues> values_;   //!< binary: rows staged row-major (capacity kept)
};

}  // namespace haptics::server
