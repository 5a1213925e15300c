#pragma once
// Writing files so that a crash or power loss leaves either the old file or the new one,
// never a torn one: write a temporary file beside the target, fsync it, rename it over the
// target, fsync the folder.

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <string_view>

#include "touchshell/core/result.h"

namespace touchshell {

// The file-system calls that takes, behind an interface so that a test can stand in a disk
// that loses what was not synced (tests/core/atomic_file_test.cpp). Each is its POSIX
// namesake: -1 with errno set on failure.
class FileSystemCalls {
 public:
  virtual ~FileSystemCalls() = default;
  virtual int make_temporary(std::string& name_template) = 0;  // mkstemp: XXXXXX at the end becomes the name
  virtual ssize_t write(int fd, const void* data, size_t size) = 0;
  virtual int set_mode(int fd, mode_t mode) = 0;  // fchmod
  virtual int sync(int fd) = 0;                   // fsync
  virtual int close(int fd) = 0;
  virtual int rename(const std::string& from, const std::string& to) = 0;
  virtual int open_folder(const std::string& folder) = 0;  // open(O_RDONLY | O_DIRECTORY)
  virtual int remove(const std::string& path) = 0;         // unlink
  virtual int open_file(const std::string& path) = 0;      // open(O_RDONLY)
  virtual int link(const std::string& from, const std::string& to) = 0;  // link: a second name for from's file
};

// The machine's own.
FileSystemCalls& posix_file_system();

Status write_file_atomically(const std::filesystem::path& path, std::string_view content, FileSystemCalls& fs = posix_file_system());

// Gives an existing file a second name, target, that a power cut leaves naming the old
// file there or this one whole: the file is synced, linked under a temporary name beside
// target, renamed over it, and target's folder synced. The two share the data, so nothing is
// copied. Fails, leaving target as it was, where the file system has no hard links or
// target is on another one (the caller copies then).
Status link_file_atomically(const std::filesystem::path& file, const std::filesystem::path& target,
                            FileSystemCalls& fs = posix_file_system());

}  // namespace touchshell
