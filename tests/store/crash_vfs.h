#pragma once
// Power loss as a disk sees it, for SQLite: a VFS that keeps each file twice, as the program
// sees it and as it would be after a power cut (what the last sync made durable). SQLite's
// own crash tests (test6.c) work the same way; this one is written for these tests.
//
// Every write, truncation and sync counts as one step. At the step asked for the power goes:
// nothing that was not synced survives, and if that step is a write, a random choice of its
// 512-byte sectors reaches the disk (a torn page). From then on every call fails, as a dead
// machine's would. `persist` then writes the durable images over the real files, so that a
// store opened with SQLite's own VFS sees what a reboot would.
//
// Simplifications, on purpose: one connection (locks are not kept; the store has one), the
// shared memory of WAL mode lives in memory and is lost (as it is in a power cut), a delete
// is durable at once (SQLite deletes only what a synced checkpoint has made useless), and a
// file's existence is durable from its first sync.

#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace touchshell::testing {

class CrashVfs {
 public:
  // Loads the files in `folder` whose names start with `prefix` (touchshell.db and its
  // -wal) as the durable state; `seed` chooses the torn sectors.
  CrashVfs(const std::filesystem::path& folder, const std::string& prefix, uint32_t seed);
  ~CrashVfs();
  CrashVfs(const CrashVfs&) = delete;
  CrashVfs& operator=(const CrashVfs&) = delete;

  // Makes this the default VFS (so that code opening databases uses it unchanged), and back.
  void make_default();
  static void restore_default();

  // The power goes at step `step` (1 is the first write, truncation or sync).
  void crash_at(uint64_t step) { crash_at_ = step; }
  uint64_t steps() const { return steps_; }
  bool crashed() const { return crashed_; }
  // What a sync had made durable, written over the real files (removing those never synced).
  void persist() const;

  struct FileState {
    std::string current, durable;
    bool durable_exists = false;
    std::vector<std::unique_ptr<char[]>> shm;  // WAL mode's shared memory regions
  };

 private:
  friend struct CrashVfsCalls;
  // A write, truncation or sync is about to happen; false: the power went instead.
  bool step(FileState* file, const void* write, int amount, int64_t offset);

  sqlite3_vfs vfs_{};
  sqlite3_vfs* real_ = nullptr;
  std::filesystem::path folder_;
  std::string prefix_, name_;
  std::map<std::string, std::shared_ptr<FileState>> files_;  // by full path; an open handle keeps a deleted one
  std::mt19937 rng_;
  uint64_t steps_ = 0, crash_at_ = std::numeric_limits<uint64_t>::max();
  bool crashed_ = false;
};

}  // namespace touchshell::testing
