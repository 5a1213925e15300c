#include "crash_vfs.h"

#include <atomic>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace touchshell::testing {

struct CrashVfsCalls {
  struct Handle {
    CrashVfs* vfs;
    std::shared_ptr<CrashVfs::FileState> state;
  };
  // What SQLite allocates per open file: its handle first, then ours (standard layout, so
  // that the one converts to the other).
  struct File {
    sqlite3_file base;
    Handle* handle;
  };

  static CrashVfs& of(sqlite3_vfs* vfs) { return *static_cast<CrashVfs*>(vfs->pAppData); }
  static Handle& of(sqlite3_file* file) { return *reinterpret_cast<File*>(file)->handle; }

  static int close(sqlite3_file* file) {
    delete reinterpret_cast<File*>(file)->handle;
    return SQLITE_OK;
  }

  static int read(sqlite3_file* file, void* out, int amount, sqlite3_int64 offset) {
    Handle& f = of(file);
    if (f.vfs->crashed_) return SQLITE_IOERR_READ;
    const std::string& data = f.state->current;
    const auto size = static_cast<sqlite3_int64>(data.size());
    const auto n = offset >= size ? 0 : std::min<sqlite3_int64>(amount, size - offset);
    if (n > 0) std::memcpy(out, data.data() + offset, static_cast<size_t>(n));
    if (n == amount) return SQLITE_OK;
    std::memset(static_cast<char*>(out) + n, 0, static_cast<size_t>(amount - n));  // SQLite asks for the rest zeroed
    return SQLITE_IOERR_SHORT_READ;
  }

  static int write(sqlite3_file* file, const void* in, int amount, sqlite3_int64 offset) {
    Handle& f = of(file);
    if (!f.vfs->step(f.state.get(), in, amount, offset)) return SQLITE_IOERR_WRITE;
    std::string& data = f.state->current;
    const auto end = static_cast<size_t>(offset) + static_cast<size_t>(amount);
    if (data.size() < end) data.resize(end, '\0');
    std::memcpy(data.data() + offset, in, static_cast<size_t>(amount));
    return SQLITE_OK;
  }

  static int truncate(sqlite3_file* file, sqlite3_int64 size) {
    Handle& f = of(file);
    if (!f.vfs->step(f.state.get(), nullptr, 0, 0)) return SQLITE_IOERR_TRUNCATE;
    f.state->current.resize(static_cast<size_t>(size), '\0');
    return SQLITE_OK;
  }

  static int sync(sqlite3_file* file, int) {
    Handle& f = of(file);
    if (!f.vfs->step(f.state.get(), nullptr, 0, 0)) return SQLITE_IOERR_FSYNC;
    f.state->durable = f.state->current;
    f.state->durable_exists = true;
    return SQLITE_OK;
  }

  static int file_size(sqlite3_file* file, sqlite3_int64* size) {
    Handle& f = of(file);
    if (f.vfs->crashed_) return SQLITE_IOERR_FSTAT;
    *size = static_cast<sqlite3_int64>(f.state->current.size());
    return SQLITE_OK;
  }

  static int lock(sqlite3_file*, int) { return SQLITE_OK; }  // one connection: nothing to wait for
  static int check_reserved(sqlite3_file*, int* out) {
    *out = 0;
    return SQLITE_OK;
  }
  static int file_control(sqlite3_file*, int, void*) { return SQLITE_NOTFOUND; }
  static int sector_size(sqlite3_file*) { return 512; }
  // As SQLite's unix VFS says of Linux files: a write damages no byte outside it. The torn
  // write keeps to its own sectors, so this is what is tested.
  static int device_characteristics(sqlite3_file*) { return SQLITE_IOCAP_POWERSAFE_OVERWRITE; }

  static int shm_map(sqlite3_file* file, int region, int size, int extend, void volatile** out) {
    Handle& f = of(file);
    if (f.vfs->crashed_) return SQLITE_IOERR_SHMMAP;
    auto& shm = f.state->shm;
    if (static_cast<size_t>(region) >= shm.size() && !extend) {
      *out = nullptr;
      return SQLITE_OK;
    }
    while (shm.size() <= static_cast<size_t>(region)) shm.push_back(std::make_unique<char[]>(static_cast<size_t>(size)));  // zeroed
    *out = shm[static_cast<size_t>(region)].get();
    return SQLITE_OK;
  }
  static int shm_lock(sqlite3_file*, int, int, int) { return SQLITE_OK; }
  static void shm_barrier(sqlite3_file*) { std::atomic_thread_fence(std::memory_order_seq_cst); }
  static int shm_unmap(sqlite3_file* file, int delete_too) {
    if (delete_too) of(file).state->shm.clear();
    return SQLITE_OK;
  }

  static constexpr sqlite3_io_methods kMethods = {
      2,          close,       read,        write,          truncate,    sync,      file_size,  lock,    lock, check_reserved,
      file_control, sector_size, device_characteristics, shm_map, shm_lock, shm_barrier, shm_unmap, nullptr, nullptr};

  static int open(sqlite3_vfs* vfs, sqlite3_filename name, sqlite3_file* file, int flags, int* out_flags) {
    CrashVfs& self = of(vfs);
    file->pMethods = nullptr;  // SQLite closes only a file it was given methods for
    if (self.crashed_) return SQLITE_CANTOPEN;
    std::shared_ptr<CrashVfs::FileState> state;
    if (name == nullptr) {
      state = std::make_shared<CrashVfs::FileState>();  // a temporary file, gone with its handle
    } else {
      const std::string path = name;
      auto it = self.files_.find(path);
      if (it == self.files_.end()) {
        if ((flags & SQLITE_OPEN_CREATE) == 0) return SQLITE_CANTOPEN;
        it = self.files_.emplace(path, std::make_shared<CrashVfs::FileState>()).first;
      }
      state = it->second;
    }
    reinterpret_cast<File*>(file)->handle = new Handle{&self, std::move(state)};
    file->pMethods = &kMethods;
    if (out_flags != nullptr) *out_flags = flags;
    return SQLITE_OK;
  }

  static int remove(sqlite3_vfs* vfs, const char* name, int) {
    CrashVfs& self = of(vfs);
    if (self.crashed_) return SQLITE_IOERR_DELETE;
    self.files_.erase(name);
    return SQLITE_OK;
  }

  static int access(sqlite3_vfs* vfs, const char* name, int, int* out) {
    CrashVfs& self = of(vfs);
    if (self.crashed_) return SQLITE_IOERR_ACCESS;
    *out = self.files_.count(name) > 0 ? 1 : 0;
    return SQLITE_OK;
  }

  static int full_pathname(sqlite3_vfs*, const char* name, int size, char* out) {
    const std::string full = std::filesystem::absolute(name).lexically_normal().string();
    if (full.size() + 1 > static_cast<size_t>(size)) return SQLITE_CANTOPEN;
    std::memcpy(out, full.c_str(), full.size() + 1);
    return SQLITE_OK;
  }

  // The rest is the machine's, not the disk's: SQLite's own VFS answers.
  static sqlite3_vfs* real(sqlite3_vfs* vfs) { return of(vfs).real_; }
  static void* dl_open(sqlite3_vfs* v, const char* f) { return real(v)->xDlOpen(real(v), f); }
  static void dl_error(sqlite3_vfs* v, int n, char* e) { real(v)->xDlError(real(v), n, e); }
  static void (*dl_sym(sqlite3_vfs* v, void* h, const char* s))(void) { return real(v)->xDlSym(real(v), h, s); }
  static void dl_close(sqlite3_vfs* v, void* h) { real(v)->xDlClose(real(v), h); }
  static int randomness(sqlite3_vfs* v, int n, char* out) { return real(v)->xRandomness(real(v), n, out); }
  static int sleep_for(sqlite3_vfs* v, int us) { return real(v)->xSleep(real(v), us); }
  static int current_time(sqlite3_vfs* v, double* t) { return real(v)->xCurrentTime(real(v), t); }
  static int last_error(sqlite3_vfs* v, int n, char* e) { return real(v)->xGetLastError(real(v), n, e); }
  static int current_time_64(sqlite3_vfs* v, sqlite3_int64* t) { return real(v)->xCurrentTimeInt64(real(v), t); }
};

CrashVfs::CrashVfs(const std::filesystem::path& folder, const std::string& prefix, uint32_t seed)
    : folder_(std::filesystem::absolute(folder).lexically_normal()), rng_(seed) {
  real_ = sqlite3_vfs_find("unix");
  if (real_ == nullptr) throw std::runtime_error("crash VFS: SQLite has no unix VFS to lean on");
  std::ostringstream name;
  name << "touchshell-crash-" << static_cast<const void*>(this);
  name_ = name.str();
  for (const auto& entry : std::filesystem::directory_iterator(folder_)) {
    const std::string file = entry.path().filename().string();
    if (!entry.is_regular_file() || !file.starts_with(prefix) || file.ends_with("-shm")) continue;
    auto state = std::make_shared<FileState>();
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    state->current = state->durable = bytes.str();
    state->durable_exists = true;
    files_.emplace(entry.path().string(), std::move(state));
  }
  prefix_ = prefix;
  vfs_.iVersion = 2;
  vfs_.szOsFile = sizeof(CrashVfsCalls::File);
  vfs_.mxPathname = 1024;
  vfs_.zName = name_.c_str();
  vfs_.pAppData = this;
  vfs_.xOpen = CrashVfsCalls::open;
  vfs_.xDelete = CrashVfsCalls::remove;
  vfs_.xAccess = CrashVfsCalls::access;
  vfs_.xFullPathname = CrashVfsCalls::full_pathname;
  vfs_.xDlOpen = CrashVfsCalls::dl_open;
  vfs_.xDlError = CrashVfsCalls::dl_error;
  vfs_.xDlSym = CrashVfsCalls::dl_sym;
  vfs_.xDlClose = CrashVfsCalls::dl_close;
  vfs_.xRandomness = CrashVfsCalls::randomness;
  vfs_.xSleep = CrashVfsCalls::sleep_for;
  vfs_.xCurrentTime = CrashVfsCalls::current_time;
  vfs_.xGetLastError = CrashVfsCalls::last_error;
  vfs_.xCurrentTimeInt64 = CrashVfsCalls::current_time_64;
  if (sqlite3_vfs_register(&vfs_, 0) != SQLITE_OK) throw std::runtime_error("crash VFS: cannot register");
}

CrashVfs::~CrashVfs() {
  restore_default();
  sqlite3_vfs_unregister(&vfs_);
}

void CrashVfs::make_default() { sqlite3_vfs_register(&vfs_, 1); }

void CrashVfs::restore_default() { sqlite3_vfs_register(sqlite3_vfs_find("unix"), 1); }

bool CrashVfs::step(FileState* file, const void* write, int amount, int64_t offset) {
  if (crashed_) return false;
  if (++steps_ < crash_at_) return true;
  crashed_ = true;
  // The write under way when the power went: each of its sectors reached the disk, or not.
  if (write != nullptr && file->durable_exists) {
    std::bernoulli_distribution reached(0.5);
    for (int start = 0; start < amount; start += 512) {
      if (!reached(rng_)) continue;
      const int n = std::min(512, amount - start);
      const auto at = static_cast<size_t>(offset + start);
      if (file->durable.size() < at + static_cast<size_t>(n)) file->durable.resize(at + static_cast<size_t>(n), '\0');
      std::memcpy(file->durable.data() + at, static_cast<const char*>(write) + start, static_cast<size_t>(n));
    }
  }
  return false;
}

void CrashVfs::persist() const {
  for (const auto& entry : std::filesystem::directory_iterator(folder_)) {
    const std::string file = entry.path().filename().string();
    if (!entry.is_regular_file() || !file.starts_with(prefix_)) continue;
    const auto it = files_.find(entry.path().string());
    if (it == files_.end() || !it->second->durable_exists) std::filesystem::remove(entry.path());
  }
  for (const auto& [path, state] : files_) {
    if (!state->durable_exists) continue;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(state->durable.data(), static_cast<std::streamsize>(state->durable.size()));
    if (!out) throw std::runtime_error("crash VFS: cannot write " + path);
  }
}

}  // namespace touchshell::testing
