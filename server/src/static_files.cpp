#include "static_files.h"

#include <algorithm>
#include <system_error>
#include <vector>

namespace haptics::server {
namespace fs = std::filesystem;

namespace {
int Hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::optional<std::string> PercentDecode(std::string_view s, bool reject_slash) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    if (i + 2 >= s.size()) return std::nullopt;
    const int hi = Hex(s[i + 1]), lo = Hex(s[i + 2]);
    if (hi < 0 || lo < 0) return std::nullopt;
    const char c = static_cast<char>(hi * 16 + lo);
    if (reject_slash && (c == '/' || c == '\0')) return std::nullopt;
    out += c;
    i += 2;
  }
  return out;
}

std::optional<fs::path> ResolveStaticPath(const fs::path& root, std::string_view url_path) {
  if (url_path.empty() || url_path.front() != '/') return std::nullopt;
  const auto decoded = PercentDecode(url_path, /*reject_slash=*/true);
  if (!decoded) return std::nullopt;
  if (decoded->find('\0') != std::string::npos || decoded->find('\\') != std::string::npos) return std::nullopt;
  // Segments: "" and "." are skipped, ".." and hidden names refused.
  std::vector<std::string> parts;
  std::size_t start = 1;
  while (start <= decoded->size()) {
    std::size_t slash = decoded->find('/', start);
    if (slash == std::string::npos) slash = decoded->size();
    const std::string seg = decoded->substr(start, slash - start);
    start = slash + 1;
    if (seg.empty() || seg == ".") continue;
    if (seg == ".." || seg.front() == '.') return std::nullopt;
    parts.push_back(seg);
  }
  std::error_code ec;
  const fs::path canon_root = fs::canonical(root, ec);
  if (ec) return std::nullopt;
  fs::path p = canon_root;
  for (const auto& seg : parts) p /= seg;
  if (fs::is_directory(p, ec)) p /= "index.html";
  const fs::path canon = fs::canonical(p, ec);
  if (ec || !fs::is_regular_file(canon, ec)) return std::nullopt;
  // Never outside the root, even through symlinks.
  const auto [r, c] = std::mismatch(canon_root.begin(), canon_root.end(), canon.begin(), canon.end());
  if (r != canon_root.end()) return std::nullopt;
  return canon;
}

std::string_view MimeType(std::string_view name) {
  const auto dot = name.rfind('.');
  std::string ext = dot == std::string_view::npos ? "" : std::string(name.substr(dot + 1));
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == "html" || ext == "htm") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json" || ext == "map") return "application/json";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "png") return "image/png";
  if (ext == "jpg" || ext == "jpeg") return "image/jpeg";
  if (ext == "gif") return "image/gif";
  if (ext == "ico") return "image/x-icon";
  if (ext == "wasm") return "application/wasm";
  if (ext == "txt" || ext == "md") return "text/plain; charset=utf-8";
  if (ext == "csv") return "text/csv; charset=utf-8";
  if (ext == "woff2") return "font/woff2";
  if (ext == "woff") return "font/woff";
  return "application/octet-stream";
}

}  // namespace haptics::server
