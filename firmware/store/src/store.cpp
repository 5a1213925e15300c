#include "touchshell/store/store.h"

#include <fmt/format.h>
#include <sodium.h>
#include <sqlite3.h>

#include <fstream>
#include <set>
#include <sstream>

#include "touchshell/core/atomic_file.h"
#include "touchshell/core/log.h"

namespace touchshell::store {
namespace {

// The schema, one entry per version: entry k takes user_version k to k + 1.
const char* const kMigrations[] = {
    R"(
CREATE TABLE calibrations (
  id INTEGER PRIMARY KEY,
  shell TEXT NOT NULL,
  created_ns INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('candidate', 'active', 'retired')),
  lut_hash TEXT NOT NULL,
  folder TEXT NOT NULL,
  metrics TEXT NOT NULL);
CREATE UNIQUE INDEX one_active_calibration_per_shell ON calibrations (shell) WHERE status = 'active';
CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE sessions (id INTEGER PRIMARY KEY, shell TEXT NOT NULL, started_ns INTEGER NOT NULL, ended_ns INTEGER);
CREATE TABLE events (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions (id),
  t_ns INTEGER NOT NULL,
  kind TEXT NOT NULL,
  region TEXT NOT NULL,
  mode TEXT NOT NULL,
  detail TEXT NOT NULL);
CREATE INDEX events_by_session ON events (session_id, t_ns);
CREATE TABLE accuracy_runs (id INTEGER PRIMARY KEY, calibration_id INTEGER REFERENCES calibrations (id), started_ns INTEGER NOT NULL, results TEXT NOT NULL);
)",
};
static_assert(std::size(kMigrations) == kSchemaVersion);

// A prepared statement, finalised on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) { rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr); }
  ~Statement() { sqlite3_finalize(s_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Status ok(const char* what) const {
    if (rc_ == SQLITE_OK) return {};
    return make_error(fmt::format("store: {}: {}", what, sqlite3_errmsg(db_)));
  }
  Statement& bind(int i, int64_t v) { sqlite3_bind_int64(s_, i, v); return *this; }
  Statement& bind(int i, const std::string& v) { sqlite3_bind_text(s_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT); return *this; }
  Statement& bind_null(int i) { sqlite3_bind_null(s_, i); return *this; }
  // SQLITE_ROW, SQLITE_DONE or an error code.
  int step() { return sqlite3_step(s_); }
  int64_t integer(int c) const { return sqlite3_column_int64(s_, c); }
  bool null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(s_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<size_t>(sqlite3_column_bytes(s_, c))) : std::string();
  }
  // Runs a statement that returns no rows.
  Status run(const char* what) {
    if (auto s = ok(what); !s) return s;
    const int r = step();
    if (r != SQLITE_DONE && r != SQLITE_ROW) return make_error(fmt::format("store: {}: {}", what, sqlite3_errmsg(db_)));
    return {};
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
  int rc_ = SQLITE_OK;
};

Result<CalibrationStatus> status_from(const std::string& s) {
  if (s == "candidate") return CalibrationStatus::candidate;
  if (s == "active") return CalibrationStatus::active;
  if (s == "retired") return CalibrationStatus::retired;
  return make_error(fmt::format("store: a calibration has the status \"{}\"", s));
}

Result<nlohmann::json> json_from(const std::string& text, const char* what) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return make_error(fmt::format("store: {} is not JSON", what));
  return j;
}

constexpr const char* kCalibrationColumns = "id, shell, created_ns, status, lut_hash, folder, metrics";

Result<CalibrationRecord> calibration_from(const Statement& s) {
  CalibrationRecord r;
  r.id = s.integer(0);
  r.shell = s.text(1);
  r.created = s.integer(2);
  auto status = status_from(s.text(3));
  if (!status) return status.error();
  r.status = *status;
  r.lut_hash = s.text(4);
  r.folder = s.text(5);
  auto metrics = json_from(s.text(6), "a calibration's metrics");
  if (!metrics) return metrics.error();
  r.metrics = std::move(*metrics);
  return r;
}

// A transaction that rolls back unless committed.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { ok_ = sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) == SQLITE_OK; }
  ~Transaction() {
    if (ok_ && !done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Status begun() const { return ok_ ? Status{} : make_error(fmt::format("store: BEGIN: {}", sqlite3_errmsg(db_))); }
  Status commit() {
    if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) return make_error(fmt::format("store: COMMIT: {}", sqlite3_errmsg(db_)));
    done_ = true;
    return {};
  }

 private:
  sqlite3* db_;
  bool ok_ = false, done_ = false;
};

}  // namespace

const char* to_string(CalibrationStatus s) {
  switch (s) {
    case CalibrationStatus::candidate: return "candidate";
    case CalibrationStatus::active: return "active";
    case CalibrationStatus::retired: return "retired";
  }
  return "?";
}

namespace {

std::string hex_of(const unsigned char* h, size_t n) {
  std::string hex;
  for (size_t i = 0; i < n; ++i) hex += fmt::format("{:02x}", h[i]);
  return hex;
}

}  // namespace

std::string content_hash(std::string_view bytes) {
  unsigned char h[crypto_generichash_BYTES];
  crypto_generichash(h, sizeof h, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), nullptr, 0);
  return hex_of(h, sizeof h);
}

Result<std::string> file_content_hash(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(fmt::format("store: {}: cannot read", file.string()));
  crypto_generichash_state state;
  crypto_generichash_init(&state, nullptr, 0, crypto_generichash_BYTES);
  std::vector<char> piece(1 << 16);
  while (in) {
    in.read(piece.data(), static_cast<std::streamsize>(piece.size()));
    const auto n = in.gcount();
    if (n > 0) crypto_generichash_update(&state, reinterpret_cast<const unsigned char*>(piece.data()), static_cast<unsigned long long>(n));
  }
  if (in.bad()) return make_error(fmt::format("store: {}: a read failed", file.string()));
  unsigned char h[crypto_generichash_BYTES];
  crypto_generichash_final(&state, h, sizeof h);
  return hex_of(h, sizeof h);
}

Status Store::exec(const char* sql) {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string m = message ? message : sqlite3_errmsg(db_);
    sqlite3_free(message);
    return make_error(fmt::format("store: {}: {}", folder_.string(), m));
  }
  return {};
}

Result<std::unique_ptr<Store>> Store::open(const std::filesystem::path& folder) {
  if (sodium_init() < 0) return make_error("store: libsodium failed to start");
  std::error_code ec;
  std::filesystem::create_directories(folder / "blobs", ec);
  if (ec) return make_error(fmt::format("store: {}: cannot create the folder: {}", folder.string(), ec.message()));
  std::unique_ptr<Store> s(new Store);
  s->folder_ = folder;
  const std::filesystem::path file = folder / "touchshell.db";
  if (sqlite3_open_v2(file.c_str(), &s->db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr) != SQLITE_OK) {
    return make_error(fmt::format("store: {}: cannot open: {}", file.string(), s->db_ ? sqlite3_errmsg(s->db_) : "out of memory"));
  }
  sqlite3_busy_timeout(s->db_, 2000);
  // WAL: readers never wait for the writer; FULL: each commit is fsynced before it returns.
  for (const char* pragma : {"PRAGMA journal_mode = WAL", "PRAGMA synchronous = FULL", "PRAGMA foreign_keys = ON"}) {
    if (auto st = s->exec(pragma); !st) return st.error();
  }
  Statement version(s->db_, "PRAGMA user_version");
  if (auto st = version.ok("PRAGMA user_version"); !st) return st.error();
  if (version.step() != SQLITE_ROW) return make_error(fmt::format("store: {}: cannot read its schema version: {}", file.string(), sqlite3_errmsg(s->db_)));
  const int64_t from = version.integer(0);
  if (from > kSchemaVersion) {
    return make_error(fmt::format("store: {}: schema version {} is newer than this build's {}; refusing to touch it", file.string(), from, kSchemaVersion));
  }
  for (int64_t v = from; v < kSchemaVersion; ++v) {
    Transaction t(s->db_);
    if (auto st = t.begun(); !st) return st.error();
    if (auto st = s->exec(kMigrations[v]); !st) return make_error(fmt::format("{} (migrating to version {})", st.error().message, v + 1));
    if (auto st = s->exec(fmt::format("PRAGMA user_version = {}", v + 1).c_str()); !st) return st.error();
    if (auto st = t.commit(); !st) return st.error();
    log::category("store").info("{}: schema migrated to version {}", file.string(), v + 1);
  }
  return s;
}

Store::~Store() {
  if (db_ != nullptr) sqlite3_close_v2(db_);
}

int Store::schema_version() const {
  Statement v(db_, "PRAGMA user_version");
  return v.step() == SQLITE_ROW ? static_cast<int>(v.integer(0)) : -1;
}

Result<std::string> Store::integrity_check() {
  std::lock_guard lock(mutex_);
  Statement s(db_, "PRAGMA integrity_check");
  if (auto st = s.ok("integrity_check"); !st) return st.error();
  std::string out;
  while (s.step() == SQLITE_ROW) out += (out.empty() ? "" : "; ") + s.text(0);
  return out;
}

std::filesystem::path Store::blob_path(const std::string& hash) const { return folder_ / "blobs" / hash; }

Result<std::string> Store::put_blob(std::string_view bytes) {
  const std::string hash = content_hash(bytes);
  if (check_blob(hash)) return hash;  // already there, whole
  if (auto s = write_file_atomically(blob_path(hash), bytes); !s) return s.error();
  return hash;
}

Result<std::string> Store::put_blob_file(const std::filesystem::path& file) {
  auto hash = file_content_hash(file);
  if (!hash) return hash.error();
  if (check_blob(*hash)) return *hash;  // already there, whole
  const Status linked = link_file_atomically(file, blob_path(*hash));
  if (linked) return *hash;
  // Another file system, or one without hard links: a copy.
  log::category("store").debug("{} (copying it instead)", linked.error().message);
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(fmt::format("store: {}: cannot read", file.string()));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return put_blob(bytes.str());
}

Status Store::check_blob(const std::string& hash) const {
  const std::filesystem::path path = blob_path(hash);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return make_error(fmt::format("store: blob {} is missing", hash));
  auto content = file_content_hash(path);
  if (!content) return make_error(fmt::format("store: blob {} cannot be read: {}", hash, content.error().message));
  if (*content != hash) return make_error(fmt::format("store: blob {} is damaged (its content has another hash)", hash));
  return {};
}

Result<int64_t> Store::add_calibration(const std::string& shell, const std::string& lut_hash, const std::string& folder,
                                       const nlohmann::json& metrics, Nanoseconds created) {
  std::lock_guard lock(mutex_);
  if (shell.empty()) return make_error("store: a calibration needs a shell profile");
  if (auto s = check_blob(lut_hash); !s) return make_error(s.error().message + " (store the lookup table first)");
  Statement s(db_, "INSERT INTO calibrations (shell, created_ns, status, lut_hash, folder, metrics) VALUES (?, ?, 'candidate', ?, ?, ?)");
  s.bind(1, shell).bind(2, created).bind(3, lut_hash).bind(4, folder).bind(5, metrics.dump());
  if (auto st = s.run("adding a calibration"); !st) return st.error();
  return sqlite3_last_insert_rowid(db_);
}

Status Store::activate_calibration(int64_t id) {
  std::lock_guard lock(mutex_);
  Transaction t(db_);
  if (auto s = t.begun(); !s) return s;
  Statement find(db_, "SELECT shell, status FROM calibrations WHERE id = ?");
  find.bind(1, id);
  if (auto s = find.ok("finding the calibration"); !s) return s;
  if (find.step() != SQLITE_ROW) return make_error(fmt::format("store: no calibration {}", id));
  const std::string shell = find.text(0);
  if (find.text(1) == "active") return {};
  Statement retire(db_, "UPDATE calibrations SET status = 'retired' WHERE shell = ? AND status = 'active'");
  retire.bind(1, shell);
  if (auto s = retire.run("retiring the active calibration"); !s) return s;
  Statement activate(db_, "UPDATE calibrations SET status = 'active' WHERE id = ?");
  activate.bind(1, id);
  if (auto s = activate.run("activating the calibration"); !s) return s;
  return t.commit();
}

Status Store::roll_back(const std::string& shell) {
  std::lock_guard lock(mutex_);
  Statement previous(db_, "SELECT id FROM calibrations WHERE shell = ? AND status = 'retired' ORDER BY created_ns DESC, id DESC LIMIT 1");
  previous.bind(1, shell);
  if (auto s = previous.ok("finding the previous calibration"); !s) return s;
  if (previous.step() != SQLITE_ROW) return make_error(fmt::format("store: shell \"{}\" has no earlier calibration to roll back to", shell));
  return activate_calibration(previous.integer(0));
}

Result<std::optional<CalibrationRecord>> Store::active_calibration(const std::string& shell) {
  std::lock_guard lock(mutex_);
  Statement s(db_, fmt::format("SELECT {} FROM calibrations WHERE shell = ? AND status = 'active'", kCalibrationColumns).c_str());
  s.bind(1, shell);
  if (auto st = s.ok("reading the active calibration"); !st) return st.error();
  if (s.step() != SQLITE_ROW) return std::optional<CalibrationRecord>{};
  auto r = calibration_from(s);
  if (!r) return r.error();
  return std::optional<CalibrationRecord>(std::move(*r));
}

Result<std::vector<CalibrationRecord>> Store::calibrations(const std::string& shell) {
  std::lock_guard lock(mutex_);
  Statement s(db_, fmt::format("SELECT {} FROM calibrations WHERE shell = ? ORDER BY created_ns DESC, id DESC", kCalibrationColumns).c_str());
  s.bind(1, shell);
  if (auto st = s.ok("listing calibrations"); !st) return st.error();
  std::vector<CalibrationRecord> out;
  while (s.step() == SQLITE_ROW) {
    auto r = calibration_from(s);
    if (!r) return r.error();
    out.push_back(std::move(*r));
  }
  return out;
}

Result<std::vector<std::string>> Store::shells() {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT DISTINCT shell FROM calibrations ORDER BY shell");
  if (auto st = s.ok("listing shells"); !st) return st.error();
  std::vector<std::string> out;
  while (s.step() == SQLITE_ROW) out.push_back(s.text(0));
  return out;
}

Result<std::vector<CalibrationRecord>> Store::prune_calibrations(const std::string& shell, int keep) {
  std::lock_guard lock(mutex_);
  if (keep < 0) return make_error(fmt::format("store: cannot keep {} calibrations", keep));
  std::vector<CalibrationRecord> pruned;
  {
    Transaction t(db_);
    if (auto s = t.begun(); !s) return s.error();
    {
      Statement old(db_, fmt::format("SELECT {} FROM calibrations WHERE shell = ? AND status != 'active' "
                                     "ORDER BY created_ns DESC, id DESC LIMIT -1 OFFSET ?",
                                     kCalibrationColumns).c_str());
      old.bind(1, shell).bind(2, static_cast<int64_t>(keep));
      if (auto st = old.ok("finding the calibrations to delete"); !st) return st.error();
      while (old.step() == SQLITE_ROW) {
        auto r = calibration_from(old);
        if (!r) return r.error();
        pruned.push_back(std::move(*r));
      }
    }
    for (const CalibrationRecord& r : pruned) {
      Statement runs(db_, "UPDATE accuracy_runs SET calibration_id = NULL WHERE calibration_id = ?");
      runs.bind(1, r.id);
      if (auto st = runs.run("unlinking a calibration's accuracy runs"); !st) return st.error();
      Statement row(db_, "DELETE FROM calibrations WHERE id = ?");
      row.bind(1, r.id);
      if (auto st = row.run("deleting a calibration"); !st) return st.error();
    }
    if (auto st = t.commit(); !st) return st.error();
  }
  // The rows are gone: a blob left by a failure from here on is swept the next time.
  if (auto swept = sweep_blobs(); !swept) log::category("store").warn("{}", swept.error().message);
  return pruned;
}

Result<int> Store::sweep_blobs() {
  std::lock_guard lock(mutex_);
  std::set<std::string> named;
  {
    Statement s(db_, "SELECT DISTINCT lut_hash FROM calibrations");
    if (auto st = s.ok("listing the blobs named"); !st) return st.error();
    while (s.step() == SQLITE_ROW) named.insert(s.text(0));
  }
  const std::filesystem::path folder = folder_ / "blobs";
  const auto now = std::filesystem::file_time_type::clock::now();
  int removed = 0;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code e;
    if (name.starts_with(".")) {
      const auto written = it->last_write_time(e);
      if (e || now - written < std::chrono::minutes(10)) continue;
    } else if (named.contains(name)) {
      continue;
    }
    if (std::filesystem::remove(it->path(), e)) {
      ++removed;
    } else if (e) {
      log::category("store").warn("{}: cannot delete: {}", it->path().string(), e.message());
    }
  }
  if (ec) return make_error(fmt::format("store: {}: cannot list: {}", folder.string(), ec.message()));
  if (removed > 0) log::category("store").info("{}: {} blobs no calibration names deleted", folder.string(), removed);
  return removed;
}

Result<int64_t> Store::begin_session(const std::string& shell, Nanoseconds started) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "INSERT INTO sessions (shell, started_ns) VALUES (?, ?)");
  s.bind(1, shell).bind(2, started);
  if (auto st = s.run("starting a session"); !st) return st.error();
  return sqlite3_last_insert_rowid(db_);
}

Status Store::end_session(int64_t session, Nanoseconds ended) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "UPDATE sessions SET ended_ns = ? WHERE id = ?");
  s.bind(1, ended).bind(2, session);
  if (auto st = s.run("ending a session"); !st) return st;
  if (sqlite3_changes(db_) != 1) return make_error(fmt::format("store: no session {}", session));
  return {};
}

Status Store::add_events(int64_t session, const std::vector<EventRecord>& events) {
  std::lock_guard lock(mutex_);
  Transaction t(db_);
  if (auto s = t.begun(); !s) return s;
  for (const EventRecord& e : events) {
    Statement s(db_, "INSERT INTO events (session_id, t_ns, kind, region, mode, detail) VALUES (?, ?, ?, ?, ?, ?)");
    s.bind(1, session).bind(2, e.t).bind(3, e.kind).bind(4, e.region).bind(5, e.mode).bind(6, e.detail.dump());
    if (auto st = s.run("adding an event"); !st) return st;
  }
  return t.commit();
}

Result<std::vector<EventRecord>> Store::events(int64_t session) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT id, session_id, t_ns, kind, region, mode, detail FROM events WHERE session_id = ? ORDER BY t_ns, id");
  s.bind(1, session);
  if (auto st = s.ok("reading events"); !st) return st.error();
  std::vector<EventRecord> out;
  while (s.step() == SQLITE_ROW) {
    auto detail = json_from(s.text(6), "an event's detail");
    if (!detail) return detail.error();
    out.push_back({s.integer(0), s.integer(1), s.integer(2), s.text(3), s.text(4), s.text(5), std::move(*detail)});
  }
  return out;
}

Result<std::vector<SessionRecord>> Store::sessions() {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT id, shell, started_ns, ended_ns FROM sessions ORDER BY started_ns DESC, id DESC");
  if (auto st = s.ok("listing sessions"); !st) return st.error();
  std::vector<SessionRecord> out;
  while (s.step() == SQLITE_ROW) {
    SessionRecord r{s.integer(0), s.text(1), s.integer(2), std::nullopt};
    if (!s.null(3)) r.ended = s.integer(3);
    out.push_back(r);
  }
  return out;
}

Status Store::delete_session(int64_t session) {
  std::lock_guard lock(mutex_);
  Transaction t(db_);
  if (auto s = t.begun(); !s) return s;
  Statement events(db_, "DELETE FROM events WHERE session_id = ?");
  events.bind(1, session);
  if (auto st = events.run("deleting a session's events"); !st) return st;
  Statement row(db_, "DELETE FROM sessions WHERE id = ?");
  row.bind(1, session);
  if (auto st = row.run("deleting a session"); !st) return st;
  if (sqlite3_changes(db_) != 1) return make_error(fmt::format("store: no session {}", session));
  return t.commit();
}

Status Store::set_setting(const std::string& key, const nlohmann::json& value) {
  std::lock_guard lock(mutex_);
  if (key.empty()) return make_error("store: a setting needs a key");
  Statement s(db_, "INSERT INTO settings (key, value) VALUES (?, ?) ON CONFLICT (key) DO UPDATE SET value = excluded.value");
  s.bind(1, key).bind(2, value.dump());
  return s.run("writing a setting");
}

Result<std::optional<nlohmann::json>> Store::setting(const std::string& key) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT value FROM settings WHERE key = ?");
  s.bind(1, key);
  if (auto st = s.ok("reading a setting"); !st) return st.error();
  if (s.step() != SQLITE_ROW) return std::optional<nlohmann::json>{};
  auto j = json_from(s.text(0), "a setting");
  if (!j) return j.error();
  return std::optional<nlohmann::json>(std::move(*j));
}

Result<int64_t> Store::add_accuracy_run(std::optional<int64_t> calibration, Nanoseconds started, const nlohmann::json& results) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "INSERT INTO accuracy_runs (calibration_id, started_ns, results) VALUES (?, ?, ?)");
  if (calibration) {
    s.bind(1, *calibration);
  } else {
    s.bind_null(1);
  }
  s.bind(2, started).bind(3, results.dump());
  if (auto st = s.run("adding an accuracy run"); !st) return st.error();
  return sqlite3_last_insert_rowid(db_);
}

Result<std::vector<nlohmann::json>> Store::accuracy_runs() {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT id, calibration_id, started_ns, results FROM accuracy_runs ORDER BY started_ns DESC, id DESC");
  if (auto st = s.ok("listing accuracy runs"); !st) return st.error();
  std::vector<nlohmann::json> out;
  while (s.step() == SQLITE_ROW) {
    auto results = json_from(s.text(3), "an accuracy run's results");
    if (!results) return results.error();
    out.push_back({{"id", s.integer(0)}, {"calibration", s.null(1) ? nlohmann::json() : nlohmann::json(s.integer(1))}, {"started_ns", s.integer(2)}, {"results", *results}});
  }
  return out;
}

}  // namespace touchshell::store
