#pragma once
// Helpers shared by the tests: where the shared test data lives, temporary folders, and
// running a program.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace touchshell::testing {

// The project's source folder (for board/sim and other checked-in files).
std::filesystem::path source_dir();

// ../shared/data/meshes/<name>. When it is missing the calling test fails in CI
// (CI=true: the data must be there) and is skipped with the reason elsewhere. Use through
// TOUCHSHELL_REQUIRE_SHARED_MESH, which returns from the test.
std::filesystem::path shared_mesh(const std::string& name);
bool running_in_ci();

#define TOUCHSHELL_REQUIRE_SHARED_MESH(var, name)                                       \
  const std::filesystem::path var = ::touchshell::testing::shared_mesh(name);          \
  if (!std::filesystem::exists(var)) {                                                  \
    if (::touchshell::testing::running_in_ci()) {                                       \
      FAIL() << "shared test data missing in CI: " << var;                              \
    }                                                                                   \
    GTEST_SKIP() << "shared test data missing: " << var                                 \
                 << " (set TOUCHSHELL_SHARED_DIR at configure time)";                   \
  }

// A fresh folder under the system temp folder, removed when this goes out of scope.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

void write_file(const std::filesystem::path& path, const std::string& content);
std::string read_file(const std::filesystem::path& path);

struct ProgramResult {
  int exit_code = -1;  // -1 when killed by a signal
  int signal = 0;
  std::string out;
  std::string err;
};

// Runs a program to completion with stdout and stderr captured.
ProgramResult run_program(const std::vector<std::string>& argv);

// A program running in the background (a daemon under test), its stderr in `log` and its
// stdout discarded; killed if it still runs when this goes out of scope.
class BackgroundProgram {
 public:
  BackgroundProgram(const std::vector<std::string>& argv, std::filesystem::path log);
  ~BackgroundProgram();
  BackgroundProgram(const BackgroundProgram&) = delete;
  BackgroundProgram& operator=(const BackgroundProgram&) = delete;
  int pid() const { return pid_; }
  std::string log() const;
  // Whether the log came to contain `text` within `timeout`.
  bool wait_for_log(const std::string& text, std::chrono::milliseconds timeout) const;
  // Sends a signal; false if the program is gone.
  bool signal(int number);
  // The exit status (128 + the signal when killed by one), or -1 if it was still running
  // after `timeout` (then it is killed).
  int wait_exit(std::chrono::milliseconds timeout);

 private:
  int pid_ = -1;
  bool reaped_ = false;
  std::filesystem::path log_;
};

}  // namespace touchshell::testing
