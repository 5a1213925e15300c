#pragma once
// The newest value of something one thread writes and another reads, without either
// waiting on the other for longer than a pointer swap: sensing publishes touch frames, the
// render thread takes the newest at each frame (DESIGN.md §2).

#include <memory>
#include <mutex>

namespace touchshell {

template <typename T>
class Latest {
 public:
  void set(T value) {
    auto next = std::make_shared<const T>(std::move(value));
    std::lock_guard lock(mutex_);
    value_ = std::move(next);
    ++version_;
  }
  // Null until the first set().
  std::shared_ptr<const T> get() const {
    std::lock_guard lock(mutex_);
    return value_;
  }
  uint64_t version() const {
    std::lock_guard lock(mutex_);
    return version_;
  }

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const T> value_;
  uint64_t version_ = 0;
};

}  // namespace touchshell
