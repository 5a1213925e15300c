// The event stream's hub: every subscriber gets every event; a slow one loses its oldest.
#include "touchshell/web/event_stream.h"

#include <gtest/gtest.h>

#include <thread>

namespace touchshell::web {
namespace {

TEST(EventStream, MessagesAreOneSseEventEach) {
  EXPECT_EQ(sse_message("touch", {{"text", "a\nb"}}), "event: touch\ndata: {\"text\":\"a\\nb\"}\n\n");
}

TEST(EventHub, EverySubscriberGetsEveryEventInOrder) {
  EventHub hub;
  auto a = hub.subscribe(), b = hub.subscribe();
  hub.publish("one", 1);
  hub.publish("two", 2);
  for (auto& s : {a, b}) {
    EXPECT_EQ(*s->next(std::chrono::milliseconds(0)), sse_message("one", 1));
    EXPECT_EQ(*s->next(std::chrono::milliseconds(0)), sse_message("two", 2));
    EXPECT_FALSE(s->next(std::chrono::milliseconds(1)));
  }
  hub.unsubscribe(a);
  hub.publish("three", 3);
  EXPECT_FALSE(a->next(std::chrono::milliseconds(0)));
  EXPECT_TRUE(b->next(std::chrono::milliseconds(0)));
}

TEST(EventHub, ASlowSubscriberLosesItsOldestEventsAndTheHubNeverWaits) {
  EventHub hub(3, 2);
  auto s = hub.subscribe();
  for (int i = 0; i < 10; ++i) hub.publish("n", i);
  EXPECT_EQ(s->dropped(), 7u);
  EXPECT_EQ(*s->next(std::chrono::milliseconds(0)), sse_message("n", 7));
  // Capacity of subscribers.
  EXPECT_TRUE(hub.subscribe());
  EXPECT_FALSE(hub.subscribe());
}

TEST(EventHub, ClosingWakesAWaitingSubscriber) {
  EventHub hub;
  auto s = hub.subscribe();
  std::thread closer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    hub.close();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(s->next(std::chrono::seconds(10)));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_TRUE(s->closed());
  closer.join();
  EXPECT_FALSE(hub.subscribe());
}

TEST(EventHub, APublishOrACloseCallsTheWakerAndDrainTakesEverythingWaiting) {
  EventHub hub;
  auto s = hub.subscribe();
  int woken = 0;
  s->set_waker([&] { ++woken; });
  hub.publish("touch", {{"region", "lips"}});
  hub.publish("state", {{"state", "training"}});
  EXPECT_EQ(woken, 2);
  std::string out;
  EXPECT_EQ(s->drain_into(out), 2u);
  EXPECT_EQ(out, sse_message("touch", {{"region", "lips"}}) + sse_message("state", {{"state", "training"}}));
  EXPECT_EQ(s->drain_into(out), 0u) << "nothing is waiting now";
  hub.close();
  EXPECT_EQ(woken, 3);
  s->set_waker(nullptr);
}

}  // namespace
}  // namespace touchshell::web
