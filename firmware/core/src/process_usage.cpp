#include "touchshell/core/process_usage.h"

#include <fmt/format.h>
#include <malloc.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace touchshell {
namespace {

// The number after "key:" on its line, if there is one.
bool field(std::string_view text, std::string_view key, long& out) {
  for (size_t at = 0; at < text.size();) {
    const size_t end = std::min(text.find('\n', at), text.size());
    std::string_view line = text.substr(at, end - at);
    at = end + 1;
    if (!line.starts_with(key) || line.size() <= key.size() || line[key.size()] != ':') continue;
    line.remove_prefix(key.size() + 1);
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    return std::from_chars(line.data(), line.data() + line.size(), out).ec == std::errc();
  }
  return false;
}

}  // namespace

Result<ProcessUsage> parse_proc_status(std::string_view text) {
  long resident_kb = 0, anon_kb = 0, file_kb = 0, threads = 0;
  if (!field(text, "VmRSS", resident_kb)) return make_error("process status: no VmRSS line");
  if (!field(text, "RssAnon", anon_kb)) return make_error("process status: no RssAnon line");
  if (!field(text, "RssFile", file_kb)) return make_error("process status: no RssFile line");
  if (!field(text, "Threads", threads)) return make_error("process status: no Threads line");
  ProcessUsage u;
  u.resident_mb = static_cast<double>(resident_kb) / 1024.0;
  u.resident_anon_mb = static_cast<double>(anon_kb) / 1024.0;
  u.resident_file_mb = static_cast<double>(file_kb) / 1024.0;
  u.threads = static_cast<int>(threads);
  return u;
}

Result<ProcessUsage> process_usage() {
  std::ifstream in("/proc/self/status");
  if (!in) return make_error("/proc/self/status: cannot read");
  std::stringstream text;
  text << in.rdbuf();
  auto usage = parse_proc_status(text.str());
  if (!usage) return usage.error();
  std::error_code ec;
  int files = 0;
  for (auto it = std::filesystem::directory_iterator("/proc/self/fd", ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) ++files;
  if (ec) return make_error(fmt::format("/proc/self/fd: cannot list: {}", ec.message()));
  usage->open_files = files - 1;  // less the one listing it
  const struct mallinfo2 heap = mallinfo2();
  usage->heap_in_use_mb = static_cast<double>(heap.uordblks + heap.hblkhd) / (1024.0 * 1024.0);
  usage->heap_free_mb = static_cast<double>(heap.fordblks) / (1024.0 * 1024.0);
  return usage;
}

void return_free_memory() { malloc_trim(0); }

}  // namespace touchshell
