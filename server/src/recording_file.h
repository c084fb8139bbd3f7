// An experiment's recording streamed to disk while it runs: `<dir>/<id>.rec`,
// append-only. The format (RecordingFileHeader): two text lines,
//   haptics-recording 1 float64le 23\n
//   t,x_m,x_s,...\n                       (kTelemetryFields, the CSV header)
// then one row per recorded sample: its kTelemetryFields.size() values as
// little-endian IEEE-754 float64, in that order (184 bytes a row), nothing between
// rows. A reader takes the rows from the byte after the second newline; bytes past the
// last whole row are a write cut short by a crash. In Python:
// numpy.fromfile(path, "<f8", offset=len(header)).reshape(-1, 23). The rows are the
// doubles the loop computed, bit for bit; recording.csv is the same rows as text.
//
// Why not the CSV itself: its text costs about 1 µs a row (23 shortest round-trip
// numbers), 0.26 s/s at 256 experiments × 1 kHz, a quarter of this 2-core machine's
// spare time at that load, and 400 bytes a row on disk instead of 184. With the writer
// formatting it at nice +5 it fell behind, and the publisher, standing in, formatted
// in its passes: telemetry collapsed to 1-2 % of the frames in some runs. A row is now
// a memcpy; the CSV is made when a download asks for it (max_rows rows at most).
//
// The publisher hands the rows the recording takes to the file's sink
// (RecordingSink); the writer thread (RecordingWriter, never the real-time thread nor
// the publisher while it keeps up) copies them into a buffer and writes the buffer
// to the file (write(2)) at least every kFlushInterval, or sooner when it holds
// kFlushBytes. What a write(2) has handed to the kernel survives a SIGKILL of the
// server (the page cache outlives the process; a power loss is another matter: no
// fsync), so after a crash the file holds every row up to the last flush, and at most
// one cut row at its end. A row waits in the sink for the writer's next round
// (kRoundNs), then at most kFlushInterval in the buffer. The publisher never formats
// nor writes while the writer is merely late (a publisher that stood in after 50 ms
// did so hundreds of times a run at 256 experiments). Only once a row has waited
// kHardPendingNs, or kHardPendingRows wait, does the publisher wait for the file and
// write them itself: memory stays bounded and no row is lost, telemetry stalls
// instead. After a crash the file lacks at most the last kFlushInterval +
// kHardPendingNs of rows (0.75 s).
//
// The writer runs at a lower CPU priority than the publisher (nice +kWriterNice): on a
// loaded machine the telemetry frames go first.
//
// The file holds the current run: a reset or a recording clear starts it again; a file
// left by an earlier server (a crash, or a stop) is kept, renamed `<id>.<n>.rec`. Its
// rows follow the recording's sample grid and `enabled`, not its max_rows: memory
// stays bounded, the file grows (184 bytes per row). It is also where the recording
// keeps its rows (Recording::KeepRowsIn): a download reads the file's first max_rows
// rows back (ReadRows), after writing out what waits, so it sees every row the
// publisher has handed over, as the in-memory recording did.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "haptics/telemetry.h"
#include "recording.h"

namespace haptics::server {

//! The file's two header lines (above).
std::string RecordingFileHeader();

class RecordingFile {
 public:
  static constexpr std::int64_t kFlushInterval = 250'000'000;  //!< [ns] between writes, at most
  static constexpr std::size_t kFlushBytes = 256 << 10;        //!< buffer that is written at once [bytes]

  //! Opens `path` (keeping an existing file as `<stem>.<n>.rec`) and writes the header.
  explicit RecordingFile(std::filesystem::path path);
  ~RecordingFile();
  RecordingFile(const RecordingFile&) = delete;
  RecordingFile& operator=(const RecordingFile&) = delete;

  //! Buffers `rows`; writes the buffer when due (now_ns: CLOCK_MONOTONIC).
  void Append(const std::vector<TelemetryRecord>& rows, std::int64_t now_ns);
  //! A new run: empties the file (header only).
  void Restart();
  //! Writes what is buffered.
  void Flush(std::int64_t now_ns);
  //! The file's first `max_rows` rows, read back from disk (what Flush has written);
  //! none if it cannot be read.
  std::vector<TelemetryRecord> Read(std::size_t max_rows) const;
  bool opened() const { return fd_ >= 0; }

  //! {"path", "rows", "bytes", "flush_interval_s", "error"} (the sink hands it to the
  //! recording after each write: Recording::SetFileStatus).
  nlohmann::json ToJson() const;
  bool wrote() const { return wrote_; }  //!< a write happened since the last ToJson
  const std::filesystem::path& path() const { return path_; }

 private:
  void Write(std::int64_t now_ns);

  std::filesystem::path path_;
  int fd_ = -1;
  std::string buffer_;  //!< bytes not yet written (capacity kept)
  long long rows_ = 0, bytes_ = 0;
  std::int64_t last_write_ns_ = 0;
  std::string error_;  //!< the first write error; writing stops then
  mutable bool wrote_ = true;
};

//! One experiment's file between the publisher and the writer thread.
class RecordingSink {
 public:
  static constexpr std::size_t kHardPendingRows = 4096;          //!< rows waiting: then the publisher writes them
  static constexpr std::int64_t kHardPendingNs = 500'000'000;    //!< [ns] a row waited: then the publisher writes it

  //! Opens the file (RecordingFile); `recording` shows its status. The file's run is
  //! the recording's generation now.
  RecordingSink(std::filesystem::path path, std::shared_ptr<Recording> recording);

  //! Publisher: the next rows of the file, in order, of the recording's `generation`
  //! (Recording::generation); a new generation is a new run, which restarts the file
  //! (rows still waiting belong to the old one and are dropped with it). Past the
  //! bounds (kHardPendingRows, kHardPendingNs: the writer stalled) it writes them
  //! itself, after waiting for the writer if it is writing this file at that moment.
  void Hand(const std::vector<TelemetryRecord>& rows, long long generation, std::int64_t now_ns);
  //! Writer (or the publisher, past the bounds): buffers what waits,
  //! writes when due (`flush`: now), and shows the file's status in the recording.
  void Drain(std::int64_t now_ns, bool flush = false);
  //! Any thread: writes what waits, then reads back the first `max_rows` rows of run
  //! `generation` (none while the file still holds another run: a clear the publisher
  //! has not handed over yet). Holds the file's lock while it reads (about 5 ms for
  //! 30 000 rows from the page cache); the publisher waits for it only at the bounds.
  std::vector<TelemetryRecord> ReadRows(long long generation, std::size_t max_rows);
  bool opened() const { return file_.opened(); }

 private:
  void DrainLocked(std::int64_t now_ns, bool flush);  //!< file_mu_ held

  std::mutex file_mu_;  //!< one drain at a time, so rows reach the file in order
  RecordingFile file_;
  std::vector<TelemetryRecord> taken_;  //!< under file_mu_: the rows being written (capacity kept)
  long long file_generation_;           //!< under file_mu_: the run the file holds
  std::shared_ptr<Recording> recording_;
  std::mutex mu_;  //!< guards the three below (held only to hand over)
  std::vector<TelemetryRecord> pending_;  //!< rows waiting for the writer (capacity kept)
  long long pending_generation_;          //!< the run they belong to (not file_generation_: a restart)
  std::int64_t pending_since_ns_ = 0;  //!< when the oldest waiting row was handed over
};

//! The writer thread of every recording file: drains each sink every kRoundNs.
class RecordingWriter {
 public:
  static constexpr std::int64_t kRoundNs = 10'000'000;  //!< [ns] between rounds
  static constexpr int kWriterNice = 5;                  //!< its nice value above the server's

  RecordingWriter() = default;
  ~RecordingWriter() { Stop(); }
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  //! Publisher: a new file (`path`; an existing one is kept as `<stem>.<n>.rec`). The
  //! writer closes it once the caller has let go of the sink and what waits is written.
  std::shared_ptr<RecordingSink> Open(std::filesystem::path path, std::shared_ptr<Recording> recording);
  void Start();
  //! Stops the thread (idempotent), then writes what waits in every sink and closes the files.
  void Stop();

 private:
  void Round(std::int64_t now_ns, bool flush);

  std::mutex mu_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::vector<std::shared_ptr<RecordingSink>> sinks_;  //!< guarded by mu_
  std::vector<std::shared_ptr<RecordingSink>> round_;  //!< the writer's copy (capacity kept)
  std::thread thread_;
};

}  // namespace haptics::server
