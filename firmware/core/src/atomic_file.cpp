#include "touchshell/core/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <utility>

namespace touchshell {
namespace {

class PosixFileSystem final : public FileSystemCalls {
 public:
  int make_temporary(std::string& name_template) override { return ::mkstemp(name_template.data()); }
  ssize_t write(int fd, const void* data, size_t size) override { return ::write(fd, data, size); }
  int set_mode(int fd, mode_t mode) override { return ::fchmod(fd, mode); }
  int sync(int fd) override { return ::fsync(fd); }
  int close(int fd) override { return ::close(fd); }
  int rename(const std::string& from, const std::string& to) override { return ::rename(from.c_str(), to.c_str()); }
  int open_folder(const std::string& folder) override { return ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); }
  int remove(const std::string& path) override { return ::unlink(path.c_str()); }
  int open_file(const std::string& path) override { return ::open(path.c_str(), O_RDONLY | O_CLOEXEC); }
  int link(const std::string& from, const std::string& to) override { return ::link(from.c_str(), to.c_str()); }
};

Error os_error(const std::filesystem::path& path, const char* what) {
  return make_error(fmt::format("{}: {}: {}", path.string(), what, std::strerror(errno)));
}

// Closes on every path out of write_file_atomically.
struct Fd {
  FileSystemCalls& fs;
  int fd = -1;
  ~Fd() {
    if (fd >= 0) fs.close(fd);
  }
};

}  // namespace

FileSystemCalls& posix_file_system() {
  static PosixFileSystem fs;
  return fs;
}

Status write_file_atomically(const std::filesystem::path& path, std::string_view content, FileSystemCalls& fs) {
  const std::filesystem::path folder = path.parent_path().empty() ? "." : path.parent_path();
  std::string temporary = (folder / ("." + path.filename().string() + ".XXXXXX")).string();
  Fd file{fs, fs.make_temporary(temporary)};
  if (file.fd < 0) return os_error(path, "cannot create a temporary file beside it");
  auto fail = [&](const char* what) {
    Error error = os_error(path, what);
    fs.remove(temporary);
    return error;
  };
  for (size_t written = 0; written < content.size();) {
    const ssize_t n = fs.write(file.fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail("cannot write");
    written += static_cast<size_t>(n);
  }
  // mkstemp makes 0600; the file is for the user and the group like any other output.
  if (fs.set_mode(file.fd, 0644) != 0) return fail("cannot set permissions");
  // The data is on the disk before its name is: a rename that reaches the disk first would
  // name an empty or torn file after a power cut.
  if (fs.sync(file.fd) != 0) return fail("cannot flush to disk");
  const int fd = std::exchange(file.fd, -1);
  if (fs.close(fd) != 0) return fail("cannot close");
  if (fs.rename(temporary, path.string()) != 0) return fail("cannot rename into place");
  Fd dir{fs, fs.open_folder(folder.string())};
  if (dir.fd < 0 || fs.sync(dir.fd) != 0) return os_error(folder, "cannot flush the folder");
  return {};
}

Status link_file_atomically(const std::filesystem::path& file, const std::filesystem::path& target, FileSystemCalls& fs) {
  static std::atomic<unsigned> counter{0};
  {
    // The data is on the disk before the new name is, as for a written file.
    Fd source{fs, fs.open_file(file.string())};
    if (source.fd < 0) return os_error(file, "cannot open");
    if (fs.sync(source.fd) != 0) return os_error(file, "cannot flush to disk");
  }
  const std::filesystem::path folder = target.parent_path().empty() ? "." : target.parent_path();
  const std::string temporary =
      (folder / fmt::format(".{}.link{}-{}", target.filename().string(), ::getpid(), counter++)).string();
  if (fs.link(file.string(), temporary) != 0) return os_error(temporary, "cannot link");
  if (fs.rename(temporary, target.string()) != 0) {
    Error error = os_error(target, "cannot rename into place");
    fs.remove(temporary);
    return error;
  }
  Fd dir{fs, fs.open_folder(folder.string())};
  if (dir.fd < 0 || fs.sync(dir.fd) != 0) return os_error(folder, "cannot flush the folder");
  return {};
}

}  // namespace touchshell
