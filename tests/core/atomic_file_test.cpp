// write_file_atomically and link_file_atomically on this machine's disk, and on a disk that
// loses power: cut at each of their calls, with every change that was not synced either
// reaching the disk or not (any order, any prefix of the data), the file is the old one or
// the new one, whole. A writer that renames before it syncs, and a link made before the
// file is synced, fail the same check, so the check can fail.
#include "touchshell/core/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "test_support.h"

namespace touchshell {
namespace {

// Files as the program sees them and as a power cut leaves them. A file's data is durable
// once synced; a name (a folder entry) once its folder is synced.
class PowerCutDisk final : public FileSystemCalls {
 public:
  explicit PowerCutDisk(uint64_t cut_at) : cut_at_(cut_at) {}

  // A file there from before, durable.
  void put(const std::string& path, const std::string& data) {
    inodes_.push_back({data, data});
    names_[path] = durable_names_[path] = inodes_.size() - 1;
  }
  // A file just written: its name durable, its data not yet synced.
  void put_unsynced(const std::string& path, const std::string& data) {
    inodes_.push_back({data, ""});
    names_[path] = durable_names_[path] = inodes_.size() - 1;
  }

  bool cut() const { return cut_; }
  uint64_t steps() const { return steps_; }

  // The disk after the reboot: each name changed since its folder's sync kept its old
  // entry or took the new one, and each file's unsynced data reached the disk up to a point.
  std::map<std::string, std::string> after_reboot(std::mt19937& rng) const {
    std::map<std::string, size_t> names = durable_names_;
    std::bernoulli_distribution reached(0.5);
    for (const auto& [name, inode] : names_) {
      if (reached(rng)) names[name] = inode;
    }
    for (const auto& [name, inode] : durable_names_) {
      if (!names_.count(name) && reached(rng)) names.erase(name);  // removed, and the removal reached the disk
    }
    std::map<std::string, std::string> files;
    for (const auto& [name, inode] : names) {
      const Inode& i = inodes_[inode];
      std::string data = i.durable;
      if (i.data != i.durable && reached(rng)) {
        data = i.data.substr(0, std::uniform_int_distribution<size_t>(0, i.data.size())(rng));
      }
      files[name] = data;
    }
    return files;
  }

  int make_temporary(std::string& name_template) override {
    if (!step()) return -1;
    name_template.replace(name_template.size() - 6, 6, std::to_string(100000 + inodes_.size()));
    inodes_.push_back({});
    names_[name_template] = inodes_.size() - 1;
    return open_fd(inodes_.size() - 1);
  }
  ssize_t write(int fd, const void* data, size_t size) override {
    if (!step()) return -1;
    const size_t n = std::min<size_t>(size, 7);  // short writes, as a pipe or a signal gives them
    inodes_[fds_.at(fd)].data.append(static_cast<const char*>(data), n);
    return static_cast<ssize_t>(n);
  }
  int set_mode(int, mode_t) override { return step() ? 0 : -1; }
  int sync(int fd) override {
    if (!step()) return -1;
    const size_t inode = fds_.at(fd);
    if (inode == kFolder) {
      durable_names_ = names_;
    } else {
      inodes_[inode].durable = inodes_[inode].data;
    }
    return 0;
  }
  int close(int fd) override {
    fds_.erase(fd);
    return step() ? 0 : -1;
  }
  int rename(const std::string& from, const std::string& to) override {
    if (!step()) return -1;
    const auto it = names_.find(from);
    if (it == names_.end()) return errno = ENOENT, -1;
    names_[to] = it->second;
    names_.erase(from);
    return 0;
  }
  int open_folder(const std::string&) override { return step() ? open_fd(kFolder) : -1; }
  int remove(const std::string& path) override {
    if (!step()) return -1;
    return names_.erase(path) > 0 ? 0 : (errno = ENOENT, -1);
  }
  int open_file(const std::string& path) override {
    if (!step()) return -1;
    const auto it = names_.find(path);
    return it == names_.end() ? (errno = ENOENT, -1) : open_fd(it->second);
  }
  int link(const std::string& from, const std::string& to) override {
    if (!step()) return -1;
    const auto it = names_.find(from);
    if (it == names_.end()) return errno = ENOENT, -1;
    if (names_.count(to)) return errno = EEXIST, -1;
    names_[to] = it->second;
    return 0;
  }

 private:
  struct Inode {
    std::string data, durable;
  };
  static constexpr size_t kFolder = static_cast<size_t>(-1);

  bool step() {
    if (cut_ || ++steps_ >= cut_at_) {
      cut_ = true;
      errno = EIO;
      return false;
    }
    return true;
  }
  int open_fd(size_t inode) {
    fds_[next_fd_] = inode;
    return next_fd_++;
  }

  uint64_t cut_at_, steps_ = 0;
  bool cut_ = false;
  std::vector<Inode> inodes_;
  std::map<std::string, size_t> names_, durable_names_;
  std::map<int, size_t> fds_;
  int next_fd_ = 3;
};

constexpr const char* kTarget = "/box/state/blobs/table";
const std::string kOld = "the old lookup table";
const std::string kNew = "the new lookup table, longer than the old one";

// Cuts `writer` at each of its calls, with `reboots` random outcomes each; returns the first
// outcome where the target is neither the old file nor the new one, whole (empty: none).
// `prepare` puts what else the writer needs on each disk first.
std::string first_torn_outcome(const std::function<Status(FileSystemCalls&)>& writer, int reboots, int* points = nullptr,
                               const std::function<void(PowerCutDisk&)>& prepare = [](PowerCutDisk&) {}) {
  PowerCutDisk whole(std::numeric_limits<uint64_t>::max());
  whole.put(kTarget, kOld);
  prepare(whole);
  if (!writer(whole)) return "the write fails without a cut";
  std::mt19937 rng(7);
  int count = 0;
  for (uint64_t cut = 1; cut <= whole.steps() + 1; ++cut) {
    PowerCutDisk disk(cut);
    disk.put(kTarget, kOld);
    prepare(disk);
    const bool returned = static_cast<bool>(writer(disk));
    for (int k = 0; k < reboots; ++k, ++count) {
      const auto files = disk.after_reboot(rng);
      const auto it = files.find(kTarget);
      const std::string found = it == files.end() ? "<missing>" : it->second;
      if (returned && found != kNew) return "cut at call " + std::to_string(cut) + ": the write returned, yet the file is '" + found + "'";
      if (found != kOld && found != kNew) return "cut at call " + std::to_string(cut) + ": the file is '" + found + "'";
    }
  }
  if (points) *points = count;
  return {};
}

TEST(AtomicFile, CutAtEveryCallThePowerLeavesTheOldFileOrTheNewOneWhole) {
  int points = 0;
  EXPECT_EQ(first_torn_outcome([](FileSystemCalls& fs) { return write_file_atomically(kTarget, kNew, fs); }, 200, &points), "");
  EXPECT_GE(points, 1000);
}

TEST(AtomicFile, TheCheckCatchesAWriterThatRenamesBeforeItSyncs) {
  // What a careless writer does: the data's sync comes after the name's.
  auto careless = [](FileSystemCalls& fs) -> Status {
    std::string temporary = std::string(kTarget) + ".XXXXXX";
    const int fd = fs.make_temporary(temporary);
    for (size_t written = 0; written < kNew.size();) {
      const ssize_t n = fs.write(fd, kNew.data() + written, kNew.size() - written);
      if (n < 0) return make_error("write");
      written += static_cast<size_t>(n);
    }
    if (fs.rename(temporary, kTarget) != 0) return make_error("rename");
    const int folder = fs.open_folder("/box/state/blobs");
    if (fs.sync(folder) != 0 || fs.sync(fd) != 0) return make_error("sync");
    return {};
  };
  EXPECT_NE(first_torn_outcome(careless, 200), "");
}

// The store takes a calibration's table as a blob by a second name for the file the
// calibration wrote (not yet synced when it is taken).
constexpr const char* kWritten = "/box/state/calibrations/7/lut.bin";
void table_just_written(PowerCutDisk& disk) { disk.put_unsynced(kWritten, kNew); }

TEST(AtomicFile, CutAtEveryCallOfALinkThePowerLeavesTheOldFileOrTheLinkedOneWhole) {
  int points = 0;
  EXPECT_EQ(first_torn_outcome([](FileSystemCalls& fs) { return link_file_atomically(kWritten, kTarget, fs); }, 300, &points,
                               table_just_written),
            "");
  EXPECT_GE(points, 1000);
}

TEST(AtomicFile, TheCheckCatchesALinkMadeBeforeTheFileIsSynced) {
  auto careless = [](FileSystemCalls& fs) -> Status {
    if (fs.link(kWritten, std::string(kTarget) + ".new") != 0 || fs.rename(std::string(kTarget) + ".new", kTarget) != 0) {
      return make_error("link");
    }
    const int folder = fs.open_folder("/box/state/blobs");
    const int file = fs.open_file(kTarget);
    if (fs.sync(folder) != 0 || fs.sync(file) != 0) return make_error("sync");
    return {};
  };
  EXPECT_NE(first_torn_outcome(careless, 300, nullptr, table_just_written), "");
}

TEST(AtomicFile, LinksAFileIntoPlaceSharingItsDataAndNamesWhatFailed) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir / "blobs");
  const auto written = dir / "lut.bin", target = dir / "blobs" / "table";
  testing::write_file(written, "the table");
  testing::write_file(target, "an older table");
  ASSERT_TRUE(link_file_atomically(written, target));
  EXPECT_EQ(testing::read_file(target), "the table");
  EXPECT_EQ(std::filesystem::hard_link_count(written), 2u);
  for (const auto& entry : std::filesystem::directory_iterator(dir / "blobs")) {
    EXPECT_EQ(entry.path().filename(), "table") << "no temporary name is left beside it";
  }
  const Status missing = link_file_atomically(dir / "no such file", target);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no such file"), std::string::npos) << missing.error().message;
  EXPECT_EQ(testing::read_file(target), "the table") << "a failed link leaves the target as it was";
}

TEST(AtomicFile, WritesOverTheFileWithItsModeAndNamesWhatFailed) {
  testing::TempDir dir;
  const auto path = dir / "table.bin";
  testing::write_file(path, "old");
  ASSERT_TRUE(write_file_atomically(path, "new content"));
  EXPECT_EQ(testing::read_file(path), "new content");
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename(), "table.bin") << "no temporary file is left beside it";
  }
  const auto missing = dir / "no such folder" / "table.bin";
  const Status s = write_file_atomically(missing, "x");
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find(missing.string()), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("temporary file"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace touchshell
