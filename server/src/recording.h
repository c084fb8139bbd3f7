// An experiment's recording: telemetry rows on a sample grid, bounded by max_rows (then
// `full`). The publisher also streams them to a file on disk (recording_file.h), which
// is not bounded by max_rows; while that file is written the rows live only there, and
// readers (CSV and MCAP downloads, memorize) read its first max_rows rows back: memory
// per experiment does not grow with its recording (184 bytes a row, 5.6 MB at 30 000
// rows, 1.4 GB for 256 experiments). Without a file (recording.dir "", or a file that
// could not be opened) the rows are kept in memory, up to max_rows.
//
// The publisher appends under the recording's own lock and formats nothing while
// holding it; readers take a copy of the rows (a memcpy) or read the file, and format
// outside the lock, so a CSV download or a slow client never makes the publisher wait
// long enough for the real-time ring to overflow. File formats live beside it
// (recording_csv.h).
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "haptics/telemetry.h"

namespace haptics {
class ObjectReader;
}

namespace haptics::server {

class RecordingSink;

struct RecordingOptions {
  bool enabled = true;
  double sample_hz = 1000;     //!< rows per simulated second [Hz]
  long long max_rows = 30000;  //!< the recording stops (full) at this many rows
};

//! A request's "recording" object: each key optional.
struct RecordingChange {
  std::optional<bool> enabled;
  std::optional<double> sample_hz;
  std::optional<long long> max_rows;
  bool clear = false;
  //! Reads {"enabled", "sample_hz", "max_rows", "clear"} at `key` of `r`;
  //! `max_rows_limit` is the server's cap.
  static std::optional<RecordingChange> Read(ObjectReader& r, const char* key, long long max_rows_limit);
  RecordingOptions AppliedTo(RecordingOptions o) const;
};

class Recording {
 public:
  explicit Recording(const RecordingOptions& options) : options_(options) {}

  //! Publisher: appends those of `rows` that fall on the sample grid (T: sample time [s]);
  //! `on_grid` receives all of those while the recording is enabled, full or not (the file's rows).
  void AppendFromPublisher(const std::vector<TelemetryRecord>& rows, double sample_time,
                           std::vector<TelemetryRecord>* on_grid = nullptr);
  //! The grid it records on: every this many steps of sample time T [s], or 0 while disabled.
  long long GridSteps(double sample_time) const;
  //! New options; rows beyond a smaller max_rows are dropped; `clear` empties it.
  void Apply(const RecordingOptions& options, bool clear);
  void Clear();
  //! Counts clears (reset, `clear`, a new run): the publisher restarts the file when it changes.
  long long generation() const;
  //! Publisher: the file's status (RecordingFile::ToJson), shown in ToJson as "file".
  void SetFileStatus(nlohmann::json status);
  //! Publisher, before the first row: from now on the rows live in `file` (the rows
  //! this recording hands to it), not in memory; readers read them back from it.
  void KeepRowsIn(std::weak_ptr<RecordingSink> file);

  struct Info {
    RecordingOptions options;
    std::size_t rows = 0;  //!< on the grid since the last clear, at most max_rows
    bool full = false;
    bool on_disk = false;  //!< the rows live in the file (KeepRowsIn), not in memory
  };
  Info info() const;
  //! The rows, up to max_rows: a copy taken under the lock, or read back from the file
  //! (format them outside: recording_csv.h, telemetry_mcap.h).
  std::vector<TelemetryRecord> Rows() const;
  //! {"enabled", "sample_hz", "rows", "max_rows", "full", "on_disk", "memory_bytes",
  //! "file"}. memory_bytes: the most its rows take in memory (0 on disk).
  nlohmann::json ToJson() const;
  //! The most `max_rows` rows take in memory: whole chunks of kChunkRows records [bytes].
  static long long MemoryBytes(long long max_rows);
  //! What the rows of `i` take in memory at most: MemoryBytes, or 0 on disk [bytes].
  static long long MemoryBytes(const Info& i) { return i.on_disk ? 0 : MemoryBytes(i.options.max_rows); }
  //! What its rows take in memory now: the chunks held [bytes].
  long long ResidentBytes() const;

 private:
  mutable std::mutex mu_;
  RecordingOptions options_;
  // The rows, in chunks of kChunkRows (188 KB): growing never copies them nor leaves
  // freed blocks behind. A doubling vector did both: at 30 000 rows it held 6.0 MB and
  // had freed 6 MB more, which glibc keeps in the publisher's arena and mlockall keeps
  // resident (the load bench's RSS at N = 256).
  static constexpr std::size_t kChunkRows = 1024;
  std::vector<std::unique_ptr<TelemetryRecord[]>> chunks_;
  std::size_t rows_ = 0;
  void Push(const TelemetryRecord& r);
  void Truncate(std::size_t rows);
  std::size_t RowsLocked() const;  //!< Info::rows; mu_ held
  std::size_t on_grid_rows_ = 0;   //!< on disk: rows on the grid since the last clear (the file's)
  long long generation_ = 0;
  nlohmann::json file_status_;  //!< null while no file is written
  std::weak_ptr<RecordingSink> file_;  //!< set: the rows live there (KeepRowsIn)
  bool on_disk_ = false;
};

//! The most memory one experiment takes [bytes], from its recording and the
//! configuration: its recording's rows in memory (none on disk), its telemetry ring,
//! its file's buffers (when on disk), and per stream client the queues and the frame
//! being built. {"recording_bytes", "ring_bytes", "file_buffer_bytes",
//! "per_client_bytes", "clients", "bound_bytes"}. A download or memorize request holds
//! its rows and their CSV (up to max_rows rows of 184 + about 400 bytes) while it is
//! answered; that is the request's, not the experiment's.
nlohmann::json MemoryBound(const Recording::Info& recording, long long ring_records, long long queue_bytes,
                           long long frame_rows, std::size_t clients);

}  // namespace haptics::server
