#pragma once
// The appliance's storage: one sqlite3 database in WAL mode with synchronous=FULL, so that a
// commit is on disk when it returns and a power cut leaves the last committed state. Schema
// changes go through migrations numbered by PRAGMA user_version. Large files (lookup tables)
// live beside it as blobs named by their BLAKE2b hash, written atomically (temporary file,
// fsync, rename, fsync of the folder), and the database refers to them by hash.
//
// It holds calibrations (candidate, active or retired, per shell profile, with their metrics
// and lookup table), settings, training sessions and their events, and accuracy-test runs.
// A shell has at most one active calibration, enforced by the database itself (a partial
// unique index), and switching is one transaction: after any crash it has the old one or
// the new one.
//
// Thread-safe: each call holds the store's lock for its whole transaction (the main loop,
// the calibration thread and the web's threads share one).

#include <chrono>
#include <filesystem>
#include <mutex>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"

struct sqlite3;

namespace touchshell::store {

inline constexpr int kSchemaVersion = 1;

// The store's times: wall-clock nanoseconds since the epoch (a record outlives a boot, so
// not the steady clock).
inline Nanoseconds wall_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

enum class CalibrationStatus { candidate, active, retired };
const char* to_string(CalibrationStatus status);

struct CalibrationRecord {
  int64_t id = 0;
  std::string shell;
  Nanoseconds created = 0;  // wall-clock nanoseconds since the epoch
  CalibrationStatus status = CalibrationStatus::candidate;
  std::string lut_hash;     // the blob of its lookup table
  std::string folder;       // where its other files are
  nlohmann::json metrics;   // its report
};

struct EventRecord {
  int64_t id = 0;
  int64_t session = 0;
  Nanoseconds t = 0;
  std::string kind;    // touch, response, mode_change, manual
  std::string region;  // touches
  std::string mode;    // normal, neurological
  nlohmann::json detail;
};

struct SessionRecord {
  int64_t id = 0;
  std::string shell;
  Nanoseconds started = 0;
  std::optional<Nanoseconds> ended;
};

class Store {
 public:
  // Opens (creating if need be) <folder>/touchshell.db and <folder>/blobs, and migrates the
  // schema to kSchemaVersion. A database newer than this build is refused.
  static Result<std::unique_ptr<Store>> open(const std::filesystem::path& folder);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  int schema_version() const;
  // "ok", or what sqlite's integrity check found.
  Result<std::string> integrity_check();

  // Blobs: written atomically, named by their hash (64 hex digits); the hash is returned.
  Result<std::string> put_blob(std::string_view bytes);
  // A file becomes a blob by a hard link where it can (a lookup table is tens of MB: the
  // calibration's folder and the store then share one copy), else by a copy. The file must
  // not be written in place afterwards (the blob's check would find it damaged).
  Result<std::string> put_blob_file(const std::filesystem::path& file);
  std::filesystem::path blob_path(const std::string& hash) const;
  // The blob exists and its content has its hash.
  Status check_blob(const std::string& hash) const;

  // A new candidate calibration; its blob must be there.
  Result<int64_t> add_calibration(const std::string& shell, const std::string& lut_hash, const std::string& folder,
                                  const nlohmann::json& metrics, Nanoseconds created);
  // Makes a candidate (or a retired one) the shell's active calibration and retires the one
  // that was, in one transaction.
  Status activate_calibration(int64_t id);
  // The most recent retired calibration becomes active again, and the active one retired.
  Status roll_back(const std::string& shell);
  Result<std::optional<CalibrationRecord>> active_calibration(const std::string& shell);
  Result<std::vector<CalibrationRecord>> calibrations(const std::string& shell);  // newest first
  Result<std::vector<std::string>> shells();
  // Keeps the shell's active calibration and its `keep` newest others (to roll back to or
  // accept) and deletes the rest in one transaction; an accuracy run of a deleted one keeps
  // its results, without the link. Then sweeps the blobs (sweep_blobs). Returns the deleted
  // calibrations: their folders are their maker's to remove.
  Result<std::vector<CalibrationRecord>> prune_calibrations(const std::string& shell, int keep);
  // Deletes every blob no calibration names, and the temporaries a power cut left (older
  // than ten minutes, so that none being written goes); returns how many. Not while a blob
  // put by another thread waits for its add_calibration.
  Result<int> sweep_blobs();

  Result<int64_t> begin_session(const std::string& shell, Nanoseconds started);
  Status end_session(int64_t session, Nanoseconds ended);
  // In one transaction.
  Status add_events(int64_t session, const std::vector<EventRecord>& events);
  Result<std::vector<EventRecord>> events(int64_t session);
  Result<std::vector<SessionRecord>> sessions();
  // A session and all its events, in one transaction (a trainee's record, deleted on request).
  Status delete_session(int64_t session);

  Status set_setting(const std::string& key, const nlohmann::json& value);
  Result<std::optional<nlohmann::json>> setting(const std::string& key);

  Result<int64_t> add_accuracy_run(std::optional<int64_t> calibration, Nanoseconds started, const nlohmann::json& results);
  Result<std::vector<nlohmann::json>> accuracy_runs();

 private:
  Store() = default;
  Status exec(const char* sql);
  std::recursive_mutex mutex_;  // recursive: a call may use another (a transaction and its reads)
  std::filesystem::path folder_;
  sqlite3* db_ = nullptr;
};

// The BLAKE2b-256 of bytes as 64 hex digits (libsodium). Pure.
std::string content_hash(std::string_view bytes);
// The same of a file's content, read in pieces (a table is never all in memory for it).
Result<std::string> file_content_hash(const std::filesystem::path& file);

}  // namespace touchshell::store
