#include "touchshell/web/static_files.h"

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <sstream>

namespace touchshell::web {

std::optional<std::filesystem::path> resolve_static(const std::filesystem::path& root, std::string_view url_path) {
  if (url_path.empty() || url_path.front() != '/') return std::nullopt;
  std::string_view rest = url_path.substr(1);
  std::filesystem::path relative;
  if (rest.empty()) relative = "index.html";
  while (!rest.empty()) {
    const size_t slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    // Empty segments ("a//b"), "." and "..", hidden files, and characters that mean
    // something to a file system other than this one.
    if (segment.empty() || segment.front() == '.' || segment.find_first_of(std::string_view("\\\0:", 3)) != std::string_view::npos) {
      return std::nullopt;
    }
    relative /= std::string(segment);
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
    if (rest.empty()) relative /= "index.html";  // "dir/"
  }
  std::error_code ec;
  const std::filesystem::path canonical_root = std::filesystem::canonical(root, ec);
  if (ec) return std::nullopt;
  const std::filesystem::path file = std::filesystem::canonical(canonical_root / relative, ec);
  if (ec || !std::filesystem::is_regular_file(file, ec)) return std::nullopt;
  // After links: still inside the root.
  const auto [r, f] = std::mismatch(canonical_root.begin(), canonical_root.end(), file.begin(), file.end());
  if (r != canonical_root.end()) return std::nullopt;
  return file;
}

std::string media_type(const std::filesystem::path& file) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "application/javascript; charset=utf-8"}, {".mjs", "application/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},   {".json", "application/json"},                     {".png", "image/png"},
      {".jpg", "image/jpeg"},                {".svg", "image/svg+xml"},                         {".ico", "image/x-icon"},
      {".wav", "audio/wav"},                 {".txt", "text/plain; charset=utf-8"},             {".md", "text/plain; charset=utf-8"},
  };
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

Result<std::string> read_whole_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(fmt::format("{}: cannot open", file.string()));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) return make_error(fmt::format("{}: cannot read", file.string()));
  return bytes.str();
}

std::filesystem::path default_panel_root() {
  std::error_code ec;
  const std::filesystem::path installed = "/usr/share/touchshell/web";
  if (std::filesystem::exists(installed / "index.html", ec)) return installed;
  return TOUCHSHELL_SOURCE_WEB_DIR;
}

}  // namespace touchshell::web
