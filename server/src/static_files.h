// Static files from the web root. Pure functions, testable without sockets.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace haptics::server {

//! Percent-decodes `s`; nullopt on a malformed escape. With `reject_slash`, an
//! encoded '/' (%2f) or NUL (%00) is refused as well.
std::optional<std::string> PercentDecode(std::string_view s, bool reject_slash);

//! Maps a URL path (query already removed) to a regular file under `root`, or
//! nullopt. Refused: malformed or encoded '/' escapes, NUL, backslashes, ".."
//! segments, hidden (dot) files, and anything whose canonical path (symlinks
//! resolved) is outside the canonical root. "/" and directories map to index.html.
std::optional<std::filesystem::path> ResolveStaticPath(const std::filesystem::path& root, std::string_view url_path);

//! Content-Type for a file name by extension ("application/octet-stream" if unknown).
std::string_view MimeType(std::string_view file_name);

}  // namespace haptics::server
