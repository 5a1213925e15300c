#include "touchshell/web/event_stream.h"

#include <algorithm>

namespace touchshell::web {

std::string sse_message(const std::string& kind, const nlohmann::json& data) {
  // dump() escapes newlines inside strings, so the data is one line as SSE needs.
  return "event: " + kind + "\ndata: " + data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n\n";
}

std::optional<std::string> EventHub::Subscriber::next(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  ready_.wait_for(lock, timeout, [this] { return closed_ || !queue_.empty(); });
  if (queue_.empty()) return std::nullopt;
  std::string message = std::move(queue_.front());
  queue_.pop_front();
  return message;
}

size_t EventHub::Subscriber::drain_into(std::string& out) {
  std::lock_guard lock(mutex_);
  const size_t n = queue_.size();
  for (const std::string& message : queue_) out += message;
  queue_.clear();
  return n;
}

void EventHub::Subscriber::set_waker(std::function<void()> waker) {
  std::lock_guard lock(mutex_);
  waker_ = std::move(waker);
}

bool EventHub::Subscriber::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

uint64_t EventHub::Subscriber::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

std::shared_ptr<EventHub::Subscriber> EventHub::subscribe() {
  std::lock_guard lock(mutex_);
  if (closed_ || subscribers_.size() >= max_subscribers_) return nullptr;
  auto s = std::make_shared<Subscriber>();
  s->capacity_ = capacity_;
  subscribers_.push_back(s);
  return s;
}

void EventHub::unsubscribe(const std::shared_ptr<Subscriber>& subscriber) {
  std::lock_guard lock(mutex_);
  std::erase(subscribers_, subscriber);
}

void EventHub::publish(const std::string& kind, const nlohmann::json& data) {
  const std::string message = sse_message(kind, data);
  std::vector<std::function<void()>> wakers;
  {
    std::lock_guard lock(mutex_);
    for (const auto& s : subscribers_) {
      {
        std::lock_guard slock(s->mutex_);
        if (s->queue_.size() >= s->capacity_) {
          s->queue_.pop_front();
          ++s->dropped_;
        }
        s->queue_.push_back(message);
        if (s->waker_) wakers.push_back(s->waker_);
      }
      s->ready_.notify_one();
    }
  }
  for (const auto& wake : wakers) wake();
}

void EventHub::close() {
  std::vector<std::function<void()>> wakers;
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
    for (const auto& s : subscribers_) {
      {
        std::lock_guard slock(s->mutex_);
        s->closed_ = true;
        if (s->waker_) wakers.push_back(s->waker_);
      }
      s->ready_.notify_all();
    }
    subscribers_.clear();
  }
  for (const auto& wake : wakers) wake();
}

size_t EventHub::subscribers() const {
  std::lock_guard lock(mutex_);
  return subscribers_.size();
}

}  // namespace touchshell::web
