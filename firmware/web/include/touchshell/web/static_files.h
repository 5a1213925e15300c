#pragma once
// The panel's files: which file a URL path names, and its media type. The path is checked
// segment by segment (no "..", no hidden files, no backslashes or NULs), and the file that
// results must lie inside the root after symbolic links are followed.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "touchshell/core/result.h"

namespace touchshell::web {

// The file under `root` for `url_path` (already percent-decoded; "/" is index.html), or
// nullopt when the path is not allowed or names no regular file.
std::optional<std::filesystem::path> resolve_static(const std::filesystem::path& root, std::string_view url_path);

// "text/html; charset=utf-8", "application/javascript", ... by extension;
// application/octet-stream for the rest.
std::string media_type(const std::filesystem::path& file);

// A whole file (the panel's and the calibrations' files are small).
Result<std::string> read_whole_file(const std::filesystem::path& file);

// The panel's folder: the installed one (/usr/share/touchshell/web) if it has an index,
// else the source tree's web/ (a build tree run).
std::filesystem::path default_panel_root();

}  // namespace touchshell::web
