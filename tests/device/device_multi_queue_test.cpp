// SPDX-License-Identifier: LGPL-3.0-or-later
// The band queue that shares a frame's rows among devices (no OpenCL): every
// row is handed out exactly once, fixed and static splits are honoured, bands
// shrink towards the end for a slow device, a failed device's band comes back.
#include <gtest/gtest.h>
#include <rendergirl/error.h>

#include <atomic>
#include <thread>
#include <vector>

#include "render/band_queue.h"

namespace rg::test {
namespace {

// Takes bands for `device` until none is left, marking the rows it got.
std::vector<Band> Drain(BandQueue& q, int device, std::vector<int>& owner, uint32_t width, uint32_t spp) {
  std::vector<Band> got;
  while (auto b = q.Take(device)) {
    for (uint32_t y = b->y0; y < b->y0 + b->rows; ++y) {
      EXPECT_EQ(owner[y], -1) << "row " << y << " handed out twice";
      owner[y] = device;
    }
    q.AddWork(device, uint64_t{b->rows} * width * spp);
    q.Complete(device, *b, 1.0);
    got.push_back(*b);
  }
  return got;
}

TEST(BandQueue, FixedBandRowsCoverTheFrameOnce) {
  std::atomic<bool> cancel{false};
  BandQueue q(64, 48, 2, 2, {5, 0}, {}, cancel);
  std::vector<int> owner(48, -1);
  auto a = Drain(q, 0, owner, 64, 2);
  q.Leave(0);
  auto b = Drain(q, 1, owner, 64, 2);
  q.Leave(1);
  for (int o : owner) EXPECT_NE(o, -1);
  ASSERT_EQ(a.size(), 10u);  // 9 bands of 5 and the last 3 rows
  EXPECT_EQ(a.back().rows, 3u);
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(q.DoneWork(), 64u * 48u * 2u);
  EXPECT_TRUE(q.AllLeft());
}

TEST(BandQueue, StaticSharesGoToTheirOwners) {
  std::atomic<bool> cancel{false};
  BandQueue q(16, 20, 1, 2, {0, 4}, {3, 17}, cancel);
  std::vector<int> owner(20, -1);
  std::vector<Band> second;
  std::thread t([&] { second = Drain(q, 1, owner, 16, 1); });
  auto first = Drain(q, 0, owner, 16, 1);
  t.join();
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].y0, 0u);
  EXPECT_EQ(first[0].rows, 3u);
  ASSERT_EQ(second.size(), 5u);  // 17 rows in bands of 4
  for (uint32_t y = 0; y < 20; ++y) EXPECT_EQ(owner[y], y < 3 ? 0 : 1) << y;
}

TEST(BandQueue, SharesThatDoNotAddUpAreRefused) {
  std::atomic<bool> cancel{false};
  EXPECT_THROW(BandQueue(8, 10, 1, 2, {}, {3, 3}, cancel), Error);
  EXPECT_THROW(BandQueue(8, 10, 1, 2, {}, {10}, cancel), Error);
}

TEST(BandQueue, FailedBandGoesToAnotherDevice) {
  std::atomic<bool> cancel{false};
  BandQueue q(8, 10, 1, 2, {}, {5, 5}, cancel);
  auto held = q.Take(1);
  ASSERT_TRUE(held);
  EXPECT_EQ(held->y0, 5u);
  q.AddWork(1, 8);
  q.Fail(1, held);
  q.Leave(1);
  std::vector<int> owner(10, -1);
  Drain(q, 0, owner, 8, 1);
  for (int o : owner) EXPECT_EQ(o, 0);
  EXPECT_EQ(q.DoneWork(), 80u) << "the failed device's partial work left the progress";
}

TEST(BandQueue, WaitingDeviceTakesABandThatComesBack) {
  std::atomic<bool> cancel{false};
  BandQueue q(8, 4, 1, 2, {4, 4}, {}, cancel);
  auto held = q.Take(1);  // the whole frame
  ASSERT_TRUE(held);
  std::optional<Band> later;
  std::thread waiter([&] { later = q.Take(0); });  // waits: device 1 may still fail
  q.Fail(1, held);
  waiter.join();
  ASSERT_TRUE(later);
  EXPECT_EQ(later->y0, 0u);
  EXPECT_EQ(later->rows, 4u);
}

TEST(BandQueue, SlowDeviceTakesSmallBandsAtTheEnd) {
  std::atomic<bool> cancel{false};
  const uint32_t w = 100, h = 10000;
  BandQueue q(w, h, 1, 2, {}, {}, cancel);
  // Device 0 is measured 100 times faster than device 1.
  auto a = q.Take(0);
  q.AddWork(0, uint64_t{a->rows} * w);
  q.Complete(0, *a, 1.0);
  auto b = q.Take(1);
  q.AddWork(1, uint64_t{b->rows} * w);
  q.Complete(1, *b, 100.0);
  auto fast = q.Take(0);
  auto slow = q.Take(1);
  ASSERT_TRUE(fast && slow);
  EXPECT_GT(fast->rows, 20 * slow->rows) << "bands follow the measured speed";
  // Each band takes at most half of the device's share of what is left.
  const uint32_t left = h - (slow->y0 + slow->rows);
  q.Complete(0, *fast, 1.0);
  q.Complete(1, *slow, 1.0);
  auto next = q.Take(0);
  ASSERT_TRUE(next);
  EXPECT_LE(next->rows, left / 2 + 1);
}

TEST(BandQueue, CancelEndsTakers) {
  std::atomic<bool> cancel{false};
  BandQueue q(8, 100, 1, 2, {1, 1}, {}, cancel);
  ASSERT_TRUE(q.Take(0));
  cancel.store(true);
  q.Wake();
  EXPECT_FALSE(q.Take(1));
}

}  // namespace
}  // namespace rg::test
