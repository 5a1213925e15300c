#pragma once
// The live event stream's hub: the daemon publishes events (touches, state, progress,
// answers, errors) from any thread; each Server-Sent Events client has its own bounded
// queue. A client that falls behind loses its oldest events; publishing never waits for a
// client.

#include <nlohmann/json.hpp>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace touchshell::web {

// One event as the SSE wire format: "event: KIND\ndata: {json}\n\n". Pure.
std::string sse_message(const std::string& kind, const nlohmann::json& data);

class EventHub {
 public:
  class Subscriber {
   public:
    // The next message, or nullopt after `timeout` (time for a keep-alive) or once the hub
    // has closed (then closed() is true).
    std::optional<std::string> next(std::chrono::milliseconds timeout);
    // Appends every waiting message to `out` without waiting; how many there were.
    size_t drain_into(std::string& out);
    // Called, on the publisher's thread and outside the hub's locks, when a message comes or
    // the hub closes (the HTTP front's stream wakes up); nullptr for none.
    void set_waker(std::function<void()> waker);
    bool closed() const;
    uint64_t dropped() const;

   private:
    friend class EventHub;
    mutable std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<std::string> queue_;
    size_t capacity_ = 0;
    uint64_t dropped_ = 0;
    bool closed_ = false;
    std::function<void()> waker_;
  };

  explicit EventHub(size_t queue_capacity = 256, size_t max_subscribers = 32)
      : capacity_(queue_capacity), max_subscribers_(max_subscribers) {}
  // nullptr when max_subscribers are already listening.
  std::shared_ptr<Subscriber> subscribe();
  void unsubscribe(const std::shared_ptr<Subscriber>& subscriber);
  void publish(const std::string& kind, const nlohmann::json& data);
  // Wakes every subscriber for good (the server is stopping).
  void close();
  size_t subscribers() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<Subscriber>> subscribers_;
  size_t capacity_, max_subscribers_;
  bool closed_ = false;
};

}  // namespace touchshell::web
