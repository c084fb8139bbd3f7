#include "recording.h"

#include <algorithm>
#include <cmath>

#include "haptics/json_reader.h"
#include "recording_file.h"
#include "rt_loop.h"

namespace haptics::server {

std::optional<RecordingChange> RecordingChange::Read(ObjectReader& parent, const char* key, long long max_rows_limit) {
  if (!parent.Has(key)) return std::nullopt;
  ObjectReader r(parent.Object(key), parent.At(key));
  RecordingChange c;
  RecordingOptions o;
  if (r.Has("enabled")) r.Bool("enabled", o.enabled), c.enabled = o.enabled;
  if (r.Has("sample_hz")) r.Number("sample_hz", o.sample_hz, 0.1, 1e6), c.sample_hz = o.sample_hz;
  if (r.Has("max_rows")) r.Integer("max_rows", o.max_rows, 1LL, max_rows_limit), c.max_rows = o.max_rows;
  r.Bool("clear", c.clear);
  r.RejectUnknown();
  return c;
}

RecordingOptions RecordingChange::AppliedTo(RecordingOptions o) const {
  if (enabled) o.enabled = *enabled;
  if (sample_hz) o.sample_hz = *sample_hz;
  if (max_rows) o.max_rows = *max_rows;
  return o;
}

namespace {

long long Every(const RecordingOptions& o, double sample_time) {
  return o.enabled ? std::max(1LL, std::llround(1.0 / (o.sample_hz * sample_time))) : 0;
}

}  // namespace

long long Recording::GridSteps(double sample_time) const {
  std::lock_guard lock(mu_);
  return Every(options_, sample_time);
}

void Recording::AppendFromPublisher(const std::vector<TelemetryRecord>& rows, double sample_time,
                                    std::vector<TelemetryRecord>* on_grid) {
  std::lock_guard lock(mu_);
  if (!options_.enabled) return;
  const long long every = Every(options_, sample_time);
  for (const TelemetryRecord& r : rows) {
    if (std::llround(r.t / sample_time) % every != 0) continue;
    if (on_grid) on_grid->push_back(r);
    if (on_disk_) {
      ++on_grid_rows_;  // the row is in on_grid, for the file
    } else if (static_cast<long long>(rows_) < options_.max_rows) {
      Push(r);
    }
  }
}

void Recording::Apply(const RecordingOptions& options, bool clear) {
  std::lock_guard lock(mu_);
  options_ = options;
  if (clear) {
    Truncate(0);
    ++generation_;
  }
  if (static_cast<long long>(rows_) > options_.max_rows) Truncate(static_cast<std::size_t>(options_.max_rows));
}

void Recording::Clear() {
  std::lock_guard lock(mu_);
  Truncate(0);
  ++generation_;
}

long long Recording::generation() const {
  std::lock_guard lock(mu_);
  return generation_;
}

void Recording::SetFileStatus(nlohmann::json status) {
  std::lock_guard lock(mu_);
  file_status_ = std::move(status);
}

void Recording::KeepRowsIn(std::weak_ptr<RecordingSink> file) {
  std::lock_guard lock(mu_);
  file_ = std::move(file);
  on_disk_ = true;
  Truncate(0);  // none yet: the publisher calls this before its first row
}

std::size_t Recording::RowsLocked() const {
  return on_disk_ ? static_cast<std::size_t>(std::min<long long>(static_cast<long long>(on_grid_rows_), options_.max_rows))
                  : rows_;
}

Recording::Info Recording::info() const {
  std::lock_guard lock(mu_);
  const std::size_t rows = RowsLocked();
  return {options_, rows, static_cast<long long>(rows) >= options_.max_rows, on_disk_};
}

std::vector<TelemetryRecord> Recording::Rows() const {
  std::shared_ptr<RecordingSink> file;
  long long generation = 0;
  std::size_t max_rows = 0;
  {
    std::lock_guard lock(mu_);
    if (!on_disk_) {
      std::vector<TelemetryRecord> out;
      out.reserve(rows_);
      for (std::size_t c = 0; c * kChunkRows < rows_; ++c) {
        const TelemetryRecord* chunk = chunks_[c].get();
        out.insert(out.end(), chunk, chunk + std::min(kChunkRows, rows_ - c * kChunkRows));
      }
      return out;
    }
    file = file_.lock();
    generation = generation_;
    max_rows = static_cast<std::size_t>(options_.max_rows);
  }
  // Outside mu_: the sink takes it to show the file's status.
  return file ? file->ReadRows(generation, max_rows) : std::vector<TelemetryRecord>{};  // none: the experiment is gone
}

long long Recording::MemoryBytes(long long max_rows) {
  const auto chunk = static_cast<long long>(kChunkRows);
  return (max_rows + chunk - 1) / chunk * chunk * static_cast<long long>(sizeof(TelemetryRecord));
}

void Recording::Push(const TelemetryRecord& r) {
  if (rows_ == chunks_.size() * kChunkRows) chunks_.push_back(std::make_unique_for_overwrite<TelemetryRecord[]>(kChunkRows));
  chunks_[rows_ / kChunkRows][rows_ % kChunkRows] = r;
  ++rows_;
}

void Recording::Truncate(std::size_t rows) {
  rows_ = std::min(rows_, rows);
  chunks_.resize((rows_ + kChunkRows - 1) / kChunkRows);  // never grows it: rows_ only falls
  if (rows == 0) on_grid_rows_ = 0;
}

long long Recording::ResidentBytes() const {
  std::lock_guard lock(mu_);
  return static_cast<long long>(chunks_.size() * kChunkRows * sizeof(TelemetryRecord));
}

nlohmann::json Recording::ToJson() const {
  const Info i = info();
  nlohmann::json file;
  {
    std::lock_guard lock(mu_);
    file = file_status_;
  }
  return {{"enabled", i.options.enabled},
          {"sample_hz", i.options.sample_hz},
          {"rows", i.rows},
          {"max_rows", i.options.max_rows},
          {"full", i.full},
          {"on_disk", i.on_disk},
          {"memory_bytes", MemoryBytes(i)},
          {"file", file}};
}

nlohmann::json MemoryBound(const Recording::Info& info, long long ring_records, long long queue_bytes,
                           long long frame_rows, std::size_t clients) {
  // A CSV row (a JSON frame's row) is at most 23 numbers of 24 characters and their separators.
  constexpr long long kCsvRowBytes = 25 * static_cast<long long>(kTelemetryFields.size());
  constexpr auto kRowBytes = static_cast<long long>(sizeof(TelemetryRecord));
  const long long recording = Recording::MemoryBytes(info);
  // RtRecord: a TelemetryRecord and its step's monotonic time; the queue holds one slot
  // more than its capacity, on whole 2 MB pages from 1 MB on (HugePageAllocator).
  const auto ring = static_cast<long long>(
      HugePageAllocator<RtRecord>::AllocatedBytes(static_cast<std::size_t>(ring_records) + 1));
  // The file's sink holds at most kHardPendingRows rows and one publisher pass (a
  // ring's worth) waiting, and as many being written (RecordingSink); the file's buffer
  // is written once it holds kFlushBytes, after one drain of them (rows as they are).
  const long long handover_rows = static_cast<long long>(RecordingSink::kHardPendingRows) + ring_records;
  const long long file_buffer =
      !info.on_disk ? 0 : static_cast<long long>(RecordingFile::kFlushBytes) + 3 * handover_rows * kRowBytes;
  // Per client: frames queued in the session and in transit (each bounded by
  // ws_queue_bytes), and the frame being built (JSON: a CSV-sized row; binary: less).
  const long long per_client = 2 * queue_bytes + frame_rows * kCsvRowBytes;
  const long long n = static_cast<long long>(clients);
  return {{"recording_bytes", recording}, {"ring_bytes", ring}, {"file_buffer_bytes", file_buffer},
          {"per_client_bytes", per_client}, {"clients", n},
          {"bound_bytes", recording + ring + file_buffer + n * per_client}};
}

}  // namespace haptics::server
