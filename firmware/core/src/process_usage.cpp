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

// jemalloc's control call: defined where the program links jemalloc (touchshelld does,
// firmware/app/CMakeLists.txt), null under glibc's malloc.
extern "C" int mallctl(const char* name, void* old_value, size_t* old_size, void* new_value, size_t new_size)
    __attribute__((weak));

namespace {

constexpr double kMb = 1024.0 * 1024.0;
constexpr unsigned kAllJemallocArenas = 4096;  // MALLCTL_ARENAS_ALL

// jemalloc's allocated and resident bytes, as of now (a new epoch refreshes its statistics).
bool jemalloc_counts(ProcessUsage& usage) {
  uint64_t epoch = 1;
  size_t epoch_size = sizeof epoch;
  if (mallctl("epoch", &epoch, &epoch_size, &epoch, sizeof epoch) != 0) return false;
  size_t allocated = 0, resident = 0, size = sizeof(size_t);
  if (mallctl("stats.allocated", &allocated, &size, nullptr, 0) != 0 ||
      mallctl("stats.resident", &resident, &size, nullptr, 0) != 0) {
    return false;
  }
  usage.allocator = "jemalloc";
  usage.heap_in_use_mb = static_cast<double>(allocated) / kMb;
  usage.heap_free_mb = static_cast<double>(resident > allocated ? resident - allocated : 0) / kMb;
  return true;
}

}  // namespace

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
  if (mallctl != nullptr && jemalloc_counts(*usage)) return usage;
  const struct mallinfo2 heap = mallinfo2();
  usage->allocator = "glibc";
  usage->heap_in_use_mb = static_cast<double>(heap.uordblks + heap.hblkhd) / kMb;
  usage->heap_free_mb = static_cast<double>(heap.fordblks) / kMb;
  return usage;
}

void return_free_memory() {
  if (mallctl != nullptr) {
    const std::string purge = fmt::format("arena.{}.purge", kAllJemallocArenas);
    if (mallctl(purge.c_str(), nullptr, nullptr, nullptr, 0) == 0) return;
  }
  malloc_trim(0);
}

}  // namespace touchshell
