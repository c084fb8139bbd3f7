#include "recording_file.h"

#include <fcntl.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <limits>
#include <string>

#include "rt_loop.h"

namespace haptics::server {

namespace {

// `<stem>.<n><ext>` for the first n that names no file.
std::filesystem::path FreeName(const std::filesystem::path& p) {
  std::error_code ec;
  for (int n = 1;; ++n) {
    auto q = p.parent_path() / (p.stem().string() + "." + std::to_string(n) + p.extension().string());
    if (!std::filesystem::exists(q, ec)) return q;
  }
}

}  // namespace

// The rows are written as the records' bytes: that is the file's format only where a
// record is its fields' doubles in order (telemetry.h asserts the size) and doubles
// are little-endian IEEE-754.
static_assert(std::endian::native == std::endian::little && std::numeric_limits<double>::is_iec559,
              "the recording file's rows are little-endian float64: write them field by field on this platform");

std::string RecordingFileHeader() {
  return "haptics-recording 1 float64le " + std::to_string(kTelemetryFields.size()) + "\n" + CsvHeader();
}

RecordingFile::RecordingFile(std::filesystem::path path) : path_(std::move(path)) {
  std::error_code ec;
  std::filesystem::create_directories(path_.parent_path(), ec);
  if (std::filesystem::exists(path_, ec)) std::filesystem::rename(path_, FreeName(path_), ec);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    error_ = "cannot open " + path_.string() + ": " + std::strerror(errno);
    return;
  }
  buffer_ = RecordingFileHeader();
  Write(0);
}

RecordingFile::~RecordingFile() {
  Flush(0);
  if (fd_ >= 0) ::close(fd_);
}

void RecordingFile::Append(const std::vector<TelemetryRecord>& rows, std::int64_t now_ns) {
  if (fd_ < 0 || !error_.empty()) return;
  buffer_.append(reinterpret_cast<const char*>(rows.data()), rows.size() * sizeof(TelemetryRecord));
  rows_ += static_cast<long long>(rows.size());
  if (buffer_.size() >= kFlushBytes || now_ns - last_write_ns_ >= kFlushInterval) Write(now_ns);
}

void RecordingFile::Restart() {
  if (fd_ < 0 || !error_.empty()) return;
  buffer_.clear();
  rows_ = 0;
  if (::ftruncate(fd_, 0) != 0) {
    error_ = "cannot truncate " + path_.string() + ": " + std::strerror(errno);
    return;
  }
  bytes_ = 0;
  buffer_ = RecordingFileHeader();
  Write(last_write_ns_);
}

void RecordingFile::Flush(std::int64_t now_ns) {
  if (!buffer_.empty()) Write(now_ns);
}

std::vector<TelemetryRecord> RecordingFile::Read(std::size_t max_rows) const {
  std::vector<TelemetryRecord> rows;
  const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return rows;
  const std::string header = RecordingFileHeader();
  std::string head(header.size(), '\0');
  struct stat st{};
  if (::pread(fd, head.data(), head.size(), 0) == static_cast<ssize_t>(head.size()) && head == header &&
      ::fstat(fd, &st) == 0) {
    // Whole rows only: bytes past the last one are a write cut short.
    const auto whole = (static_cast<std::size_t>(st.st_size) - header.size()) / sizeof(TelemetryRecord);
    rows.resize(std::min(whole, max_rows));
    const std::size_t bytes = rows.size() * sizeof(TelemetryRecord);
    auto* out = reinterpret_cast<char*>(rows.data());
    std::size_t done = 0;
    while (done < bytes) {
      const ssize_t n = ::pread(fd, out + done, bytes - done, static_cast<off_t>(header.size() + done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    rows.resize(done / sizeof(TelemetryRecord));
  }
  ::close(fd);
  return rows;
}

void RecordingFile::Write(std::int64_t now_ns) {
  last_write_ns_ = now_ns;
  if (fd_ < 0 || !error_.empty()) return;
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error_ = "cannot write " + path_.string() + ": " + std::strerror(errno);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  bytes_ += static_cast<long long>(done);
  buffer_.clear();
  wrote_ = true;
}

nlohmann::json RecordingFile::ToJson() const {
  wrote_ = false;
  return {{"path", path_.string()},
          {"rows", rows_},
          {"bytes", bytes_},
          {"flush_interval_s", static_cast<double>(kFlushInterval) * 1e-9},
          {"error", error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(error_)}};
}

RecordingSink::RecordingSink(std::filesystem::path path, std::shared_ptr<Recording> recording)
    : file_(std::move(path)),
      file_generation_(recording->generation()),
      recording_(std::move(recording)),
      pending_generation_(file_generation_) {}

void RecordingSink::Hand(const std::vector<TelemetryRecord>& rows, long long generation, std::int64_t now_ns) {
  bool stalled;
  {
    std::lock_guard lock(mu_);
    if (generation != pending_generation_) pending_.clear(), pending_generation_ = generation;
    if (pending_.empty()) pending_since_ns_ = now_ns;
    pending_.insert(pending_.end(), rows.begin(), rows.end());
    stalled = !pending_.empty() &&
              (pending_.size() >= kHardPendingRows || now_ns - pending_since_ns_ >= kHardPendingNs);
  }
  if (!stalled) return;  // the writer takes them (its next round)
  std::lock_guard file_lock(file_mu_);
  DrainLocked(now_ns, false);
}

void RecordingSink::Drain(std::int64_t now_ns, bool flush) {
  std::lock_guard file_lock(file_mu_);
  DrainLocked(now_ns, flush);
}

std::vector<TelemetryRecord> RecordingSink::ReadRows(long long generation, std::size_t max_rows) {
  std::lock_guard file_lock(file_mu_);
  DrainLocked(MonotonicNs(), true);
  if (file_generation_ != generation) return {};
  return file_.Read(max_rows);
}

void RecordingSink::DrainLocked(std::int64_t now_ns, bool flush) {
  bool restart;
  {
    std::lock_guard lock(mu_);
    taken_.swap(pending_);
    restart = pending_generation_ != file_generation_;  // a new run was handed over
    file_generation_ = pending_generation_;
  }
  if (restart) file_.Restart();
  file_.Append(taken_, now_ns);
  taken_.clear();
  if (flush) file_.Flush(now_ns);
  if (file_.wrote()) recording_->SetFileStatus(file_.ToJson());
}

std::shared_ptr<RecordingSink> RecordingWriter::Open(std::filesystem::path path, std::shared_ptr<Recording> recording) {
  auto sink = std::make_shared<RecordingSink>(std::move(path), std::move(recording));
  std::lock_guard lock(mu_);
  sinks_.push_back(sink);
  return sink;
}

void RecordingWriter::Start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "haptics-rec");
    // Below the publisher: on a loaded machine the telemetry path gets the CPU first.
    setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), getpriority(PRIO_PROCESS, 0) + kWriterNice);
    std::unique_lock lock(mu_);
    while (!stop_) {
      lock.unlock();
      Round(MonotonicNs(), false);
      lock.lock();
      wake_.wait_for(lock, std::chrono::nanoseconds(kRoundNs), [this] { return stop_; });
    }
  });
}

void RecordingWriter::Stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  Round(MonotonicNs(), true);
  std::lock_guard lock(mu_);
  sinks_.clear();  // closes the files (what waited is written)
}

void RecordingWriter::Round(std::int64_t now_ns, bool flush) {
  {
    std::lock_guard lock(mu_);
    round_ = sinks_;
  }
  for (const auto& sink : round_) sink->Drain(now_ns, flush);
  round_.clear();
  // A sink only the writer holds is done (its experiment is gone, its last rows drained
  // above: the publisher hands nothing more): written out and closed.
  std::lock_guard lock(mu_);
  for (auto it = sinks_.begin(); it != sinks_.end();) {
    if (it->use_count() == 1) {
      (*it)->Drain(now_ns, true);
      it = sinks_.erase(it);
    } else {
      ++it;
    }
  }
}

}  // namespace haptics::server
