#pragma once
// A typed publish/subscribe bus: the sensing thread publishes touch frames, and the renderer,
// the scenario, the web panel, the store and TUIO subscribe (DESIGN.md §2).
//
// Subscribers run on the publisher's thread, in the order they subscribed, and must return
// quickly: a subscriber with slow work (disk, network) hands the event to its own queue.
// Subscribing and unsubscribing are safe from any thread, also while publishing; an
// unsubscribed callback is not called again once unsubscribe() returns.

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace touchshell {

template <typename Event>
class EventBus {
 public:
  using Subscriber = std::function<void(const Event&)>;
  using Id = uint64_t;

  Id subscribe(Subscriber subscriber) {
    std::lock_guard lock(mutex_);
    const Id id = next_id_++;
    auto next = std::make_shared<std::vector<Entry>>(*subscribers_);
    next->push_back({id, std::make_shared<Subscriber>(std::move(subscriber))});
    subscribers_ = std::move(next);
    return id;
  }

  void unsubscribe(Id id) {
    std::lock_guard call_lock(calling_);  // waits out a publish that may be calling it
    std::lock_guard lock(mutex_);
    auto next = std::make_shared<std::vector<Entry>>();
    for (const Entry& e : *subscribers_) {
      if (e.id != id) next->push_back(e);
    }
    subscribers_ = std::move(next);
  }

  void publish(const Event& event) {
    std::lock_guard call_lock(calling_);
    std::shared_ptr<const std::vector<Entry>> current;
    {
      std::lock_guard lock(mutex_);
      current = subscribers_;
    }
    for (const Entry& e : *current) (*e.subscriber)(event);
  }

  size_t subscriber_count() const {
    std::lock_guard lock(mutex_);
    return subscribers_->size();
  }

 private:
  struct Entry {
    Id id;
    std::shared_ptr<Subscriber> subscriber;
  };
  mutable std::mutex mutex_;
  std::recursive_mutex calling_;  // a subscriber may subscribe or unsubscribe from its callback
  std::shared_ptr<const std::vector<Entry>> subscribers_ = std::make_shared<std::vector<Entry>>();
  Id next_id_ = 1;
};

}  // namespace touchshell
