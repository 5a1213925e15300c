#include "touchshell/app/calibration_run.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <vector>

#include "touchshell/core/log.h"

extern char** environ;

namespace touchshell::app {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("daemon");
  return l;
}

bool has_cameras(const std::filesystem::path& folder) {
  std::error_code ec;
  return !folder.empty() && std::filesystem::is_regular_file(folder / "cameras.json", ec);
}

// The child's standard error, split into lines as they come. The tool redraws its progress
// bar with carriage returns: each redraw is a line here, so that progress arrives as it
// happens.
class LineReader {
 public:
  explicit LineReader(const std::function<void(const std::string&)>& out) : out_(out) {}
  void feed(const char* bytes, size_t n) {
    for (size_t i = 0; i < n; ++i) {
      const char c = bytes[i];
      if (c == '\n' || c == '\r') {
        flush();
      } else if (line_.size() < 1024) {
        line_ += c;
      }
    }
  }
  void flush() {
    while (!line_.empty() && line_.back() == ' ') line_.pop_back();
    if (!line_.empty()) out_(line_);
    line_.clear();
  }

 private:
  const std::function<void(const std::string&)>& out_;
  std::string line_;
};

}  // namespace

Status calibrate_into_store(const CalibrationRequest& request, store::Store& store, const std::function<void(const std::string&)>& progress,
                            const std::atomic<bool>* cancel) {
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) return make_error(fmt::format("calibration: pipe failed: {}", std::strerror(errno)));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 2);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  std::vector<std::string> args = {request.tool.string(), "calibrate", "--board", request.board_file.string(), "--shell", request.shell,
                                   "--out", request.out.string()};
  if (!request.cameras.empty()) {
    args.insert(args.end(), {"--cameras", request.cameras.string()});
  } else if (request.live_cameras) {
    args.push_back("--live-cameras");
    if (!request.live_view.empty()) args.insert(args.end(), {"--live-view", request.live_view.string()});
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The daemon blocks SIGTERM and SIGINT in every thread; the child must not inherit that,
  // or stopping the daemon (or Ctrl-C) could never stop a calibration.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, request.tool.c_str(), &actions, &attributes, argv.data(), environ);
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  if (spawned != 0) {
    close(pipe_fds[0]);
    return make_error(fmt::format("calibration: cannot run {}: {}", request.tool.string(), std::strerror(spawned)));
  }
  // Its progress, until it closes its end; the cancel flag is looked at ten times a second.
  LineReader lines(progress);
  bool cancelled = false, killed = false;
  std::chrono::steady_clock::time_point terminated_at;
  for (;;) {
    if (cancel != nullptr && cancel->load() && !cancelled) {
      cancelled = true;
      terminated_at = std::chrono::steady_clock::now();
      kill(pid, SIGTERM);
    }
    if (cancelled && !killed && std::chrono::steady_clock::now() - terminated_at > std::chrono::seconds(1)) {
      kill(pid, SIGKILL);  // a child stuck in a device call; its end of the pipe closes with it
      killed = true;
    }
    pollfd p{pipe_fds[0], POLLIN, 0};
    const int ready = poll(&p, 1, 100);
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) break;
    if (ready == 0) continue;
    char buffer[512];
    const ssize_t n = read(pipe_fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // closed: the child is gone (or has closed standard error)
    lines.feed(buffer, static_cast<size_t>(n));
  }
  lines.flush();
  close(pipe_fds[0]);
  int status = 0;
  pid_t waited = -1;
  do {
    waited = waitpid(pid, &status, 0);
  } while (waited < 0 && errno == EINTR);
  if (waited != pid) return make_error(fmt::format("calibration: waitpid failed: {}", std::strerror(errno)));
  if (cancelled) {
    std::error_code ec;
    std::filesystem::remove_all(request.out, ec);
    if (ec) logger().warn("{}: the cancelled calibration's folder could not be removed: {}", request.out.string(), ec.message());
    return make_error("calibration cancelled; the previous calibration stays active");
  }
  nlohmann::json report = nlohmann::json::object();
  {
    std::ifstream r(request.out / "report.json");
    if (r) report = nlohmann::json::parse(r, nullptr, false);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || report.is_discarded() || !report.value("ok", false)) {
    std::string why = WIFSIGNALED(status) ? fmt::format("it was killed by signal {}", WTERMSIG(status)) : "it failed its gates";
    if (!report.is_discarded() && report.contains("failures")) why += ": " + report["failures"].dump();
    return make_error(fmt::format("calibration into {} failed ({}); the previous calibration stays active", request.out.string(), why));
  }
  auto hash = store.put_blob_file(request.out / "lut.bin");
  if (!hash) return hash.error();
  auto id = store.add_calibration(request.shell, *hash, request.out.string(), report, store::wall_now());
  if (!id) return id.error();
  return store.activate_calibration(*id);
}

std::optional<std::filesystem::path> stored_camera_calibration(store::Store& store, const std::string& shell,
                                                               const std::filesystem::path& state) {
  if (auto active = store.active_calibration(shell); active && *active && has_cameras((*active)->folder)) {
    return std::filesystem::path((*active)->folder);
  }
  std::optional<store::CalibrationRecord> newest;
  if (auto shells = store.shells(); shells) {
    for (const auto& s : *shells) {
      auto list = store.calibrations(s);
      if (!list) continue;
      for (const auto& c : *list) {
        if (c.metrics.value("ok", false) && has_cameras(c.folder) && (!newest || c.created > newest->created)) newest = c;
      }
    }
  }
  if (newest) return std::filesystem::path(newest->folder);
  if (has_cameras(state / "cameras")) return state / "cameras";
  return std::nullopt;
}

std::vector<std::filesystem::path> unrecorded_folders_to_remove(std::vector<WrittenFolder> folders,
                                                                const std::set<std::filesystem::path>& recorded, int keep) {
  std::erase_if(folders, [&](const WrittenFolder& f) { return recorded.contains(f.path); });
  std::sort(folders.begin(), folders.end(), [](const WrittenFolder& a, const WrittenFolder& b) { return a.written > b.written; });
  std::vector<std::filesystem::path> out;
  for (size_t i = static_cast<size_t>(std::max(keep, 0)); i < folders.size(); ++i) out.push_back(folders[i].path);
  return out;
}

std::vector<std::filesystem::path> prune_calibrations(store::Store& store, const std::string& shell,
                                                      const std::filesystem::path& calibrations_folder) {
  const auto normal = [](const std::filesystem::path& p) {
    std::error_code ec;
    auto c = std::filesystem::weakly_canonical(p, ec);
    return ec ? p.lexically_normal() : c;
  };
  const std::filesystem::path here = normal(calibrations_folder);
  std::vector<std::filesystem::path> removed;
  const auto remove = [&](const std::filesystem::path& path) {
    std::error_code e;
    std::filesystem::remove_all(path, e);
    if (e) {
      logger().warn("{}: the old calibration's folder could not be removed: {}", path.string(), e.message());
    } else {
      removed.push_back(path);
    }
  };
  auto pruned = store.prune_calibrations(shell, kKeptCalibrations);
  if (!pruned) {
    logger().warn("the old calibrations could not be deleted: {}", pruned.error().message);
    return {};  // their records stand: their folders stay too
  }
  if (!pruned->empty()) logger().info("{} old calibrations of shell \"{}\" deleted; {} kept besides the active one", pruned->size(), shell, kKeptCalibrations);
  for (const auto& r : *pruned) {
    if (const auto folder = normal(r.folder); folder.parent_path() == here) remove(folder);
  }
  // What is left and no record names: failed runs. Every shell's records name folders here
  // (a recalibration keeps another shell's cameras).
  std::set<std::filesystem::path> recorded;
  auto shells = store.shells();
  if (!shells) {
    logger().warn("the calibration folders are left as they are: {}", shells.error().message);
    return removed;
  }
  for (const auto& s : *shells) {
    auto list = store.calibrations(s);
    if (!list) {
      logger().warn("the calibration folders are left as they are: {}", list.error().message);
      return removed;
    }
    for (const auto& c : *list) recorded.insert(normal(c.folder));
  }
  std::vector<WrittenFolder> folders;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(calibrations_folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e;
    if (!it->is_directory(e) || e) continue;
    const auto written = it->last_write_time(e);
    if (!e) folders.push_back({normal(it->path()), written});
  }
  for (const auto& path : unrecorded_folders_to_remove(std::move(folders), recorded, kKeptUnrecordedRuns)) remove(path);
  if (!removed.empty()) logger().info("{}: {} folders of old or failed calibrations removed", calibrations_folder.string(), removed.size());
  return removed;
}

std::optional<CalibrationProgressLine> parse_calibration_progress(const std::string& line) {
  static const std::regex progress(R"(^\[\s*[0-9.]+ s\]\s+([0-9]+(?:\.[0-9]+)?)% (.*)$)");
  std::smatch m;
  if (!std::regex_match(line, m, progress)) return std::nullopt;
  std::string step = m[2];
  while (!step.empty() && step.back() == ' ') step.pop_back();
  return CalibrationProgressLine{std::min(100.0, std::stod(m[1])), step};
}

std::filesystem::path find_tool() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  for (const std::filesystem::path& p : {self.parent_path() / "touchshell", self.parent_path().parent_path() / "cli" / "touchshell",
                                         std::filesystem::path("/usr/bin/touchshell")}) {
    if (std::filesystem::exists(p, ec)) return p;
  }
  return "touchshell";
}

}  // namespace touchshell::app
