#include "recording_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "recording_csv.h"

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

RecordingFile::RecordingFile(std::filesystem::path path) : path_(std::move(path)) {
  std::error_code ec;
  std::filesystem::create_directories(path_.parent_path(), ec);
  if (std::filesystem::exists(path_, ec)) std::filesystem::rename(path_, FreeName(path_), ec);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    error_ = "cannot open " + path_.string() + ": " + std::strerror(errno);
    return;
  }
  buffer_ = CsvHeader();
  Write(0);
}

RecordingFile::~RecordingFile() {
  Flush(0);
  if (fd_ >= 0) ::close(fd_);
}

void RecordingFile::Append(const std::vector<TelemetryRecord>& rows, std::int64_t now_ns) {
  if (fd_ < 0 || !error_.empty()) return;
  for (const auto& r : rows) AppendCsvRow(buffer_, r);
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
  buffer_ = CsvHeader();
  Write(last_write_ns_);
}

void RecordingFile::Flush(std::int64_t now_ns) {
  if (!buffer_.empty()) Write(now_ns);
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

}  // namespace haptics::server
