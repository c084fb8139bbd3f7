// An experiment's recording streamed to disk while it runs: `<dir>/<id>.csv`, the CSV
// of recording_csv.h (header, then one row per recorded sample), append-only.
//
// The publisher (never the real-time thread) formats the rows the recording takes into
// a buffer and writes the buffer to the file (write(2)) at least every kFlushInterval,
// or sooner when it holds kFlushBytes. What a write(2) has handed to the kernel
// survives a SIGKILL of the server (the page cache outlives the process; a power loss
// is another matter: no fsync), so after a crash the file holds every row up to the
// last flush, at most kFlushInterval old, and at most one cut line at its end.
//
// The file holds the current run: a reset or a recording clear starts it again; a file
// left by an earlier server (a crash, or a stop) is kept, renamed `<id>.<n>.csv`. Its
// rows follow the recording's sample grid and `enabled`, not its max_rows: memory
// stays bounded, the file grows (about 400 bytes per row).
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "haptics/telemetry.h"

namespace haptics::server {

class RecordingFile {
 public:
  static constexpr std::int64_t kFlushInterval = 250'000'000;  //!< [ns] between writes, at most
  static constexpr std::size_t kFlushBytes = 256 << 10;        //!< buffer that is written at once [bytes]

  //! Opens `path` (keeping an existing file as `<stem>.<n>.csv`) and writes the header.
  explicit RecordingFile(std::filesystem::path path);
  ~RecordingFile();
  RecordingFile(const RecordingFile&) = delete;
  RecordingFile& operator=(const RecordingFile&) = delete;

  //! Publisher: buffers `rows`; writes the buffer when due (now_ns: CLOCK_MONOTONIC).
  void Append(const std::vector<TelemetryRecord>& rows, std::int64_t now_ns);
  //! Publisher: a new run: empties the file (header only).
  void Restart();
  //! Writes what is buffered.
  void Flush(std::int64_t now_ns);

  //! {"path", "rows", "bytes", "flush_interval_s", "error"} (the publisher hands it to
  //! the recording after each write: Recording::SetFileStatus).
  nlohmann::json ToJson() const;
  bool wrote() const { return wrote_; }  //!< a write happened since the last ToJson
  const std::filesystem::path& path() const { return path_; }

 private:
  void Write(std::int64_t now_ns);

  std::filesystem::path path_;
  int fd_ = -1;
  std::string buffer_;  //!< rows not yet written (capacity kept)
  long long rows_ = 0, bytes_ = 0;
  std::int64_t last_write_ns_ = 0;
  std::string error_;  //!< the first write error; writing stops then
  mutable bool wrote_ = true;
};

}  // namespace haptics::server
