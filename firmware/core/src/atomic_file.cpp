#include "touchshell/core/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace touchshell {
namespace {

Error os_error(const std::filesystem::path& path, const char* what) {
  return make_error(fmt::format("{}: {}: {}", path.string(), what, std::strerror(errno)));
}

// Closes on every path out of write_file_atomically.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

Status write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path folder = path.parent_path().empty() ? "." : path.parent_path();
  std::string temporary = (folder / ("." + path.filename().string() + ".XXXXXX")).string();
  Fd file{::mkstemp(temporary.data())};
  if (file.fd < 0) return os_error(path, "cannot create a temporary file beside it");
  auto fail = [&](const char* what) {
    Error error = os_error(path, what);
    ::unlink(temporary.c_str());
    return error;
  };
  for (size_t written = 0; written < content.size();) {
    const ssize_t n = ::write(file.fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail("cannot write");
    written += static_cast<size_t>(n);
  }
  // mkstemp makes 0600; the file is for the user and the group like any other output.
  if (::fchmod(file.fd, 0644) != 0) return fail("cannot set permissions");
  if (::fsync(file.fd) != 0) return fail("cannot flush to disk");
  if (::close(file.fd) != 0) {
    file.fd = -1;
    return fail("cannot close");
  }
  file.fd = -1;
  if (::rename(temporary.c_str(), path.c_str()) != 0) return fail("cannot rename into place");
  Fd dir{::open(folder.c_str(), O_RDONLY | O_DIRECTORY)};
  if (dir.fd < 0 || ::fsync(dir.fd) != 0) return os_error(folder, "cannot flush the folder");
  return {};
}

}  // namespace touchshell
