// HandleMap: the lock-free handle -> owner map of the layer's dispatch.
#include "driver/handle_map.hpp"

#include <gtest/gtest.h>
#include <openxr/openxr.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace cubexr::driver {
namespace {

XrSession session_handle(uint64_t n) {
  // Aligned, pointer-like values, as runtimes hand out.
  return reinterpret_cast<XrSession>(static_cast<uintptr_t>(0x7f0000001000ULL + n * 64));
}

TEST(HandleMap, InsertFindErase) {
  HandleMap<XrSession, int> map;
  int a = 1, b = 2;
  EXPECT_EQ(map.find(session_handle(1)), nullptr);
  EXPECT_TRUE(map.insert(session_handle(1), &a));
  EXPECT_TRUE(map.insert(session_handle(2), &b));
  EXPECT_EQ(map.find(session_handle(1)), &a);
  EXPECT_EQ(map.find(session_handle(2)), &b);
  EXPECT_EQ(map.size(), 2u);
  // Replacing keeps one entry.
  EXPECT_TRUE(map.insert(session_handle(1), &b));
  EXPECT_EQ(map.find(session_handle(1)), &b);
  EXPECT_EQ(map.size(), 2u);
  EXPECT_EQ(map.erase(session_handle(1)), &b);
  EXPECT_EQ(map.find(session_handle(1)), nullptr);
  EXPECT_EQ(map.erase(session_handle(1)), nullptr);
  EXPECT_EQ(map.find(session_handle(2)), &b);
  EXPECT_EQ(map.size(), 1u);
}

TEST(HandleMap, RejectsNullHandleAndNullValue) {
  HandleMap<XrSession, int> map;
  int a = 1;
  EXPECT_FALSE(map.insert(XR_NULL_HANDLE, &a));
  EXPECT_FALSE(map.insert(session_handle(1), nullptr));
  EXPECT_EQ(map.find(XR_NULL_HANDLE), nullptr);
  EXPECT_EQ(map.size(), 0u);
}

TEST(HandleMap, GrowsAndSurvivesChurn) {
  HandleMap<XrSession, int> map;
  std::vector<int> values(1000);
  for (uint64_t i = 0; i < values.size(); ++i)
    ASSERT_TRUE(map.insert(session_handle(i), &values[i]));
  for (uint64_t i = 0; i < values.size(); ++i) ASSERT_EQ(map.find(session_handle(i)), &values[i]);
  // Create/destroy churn (tombstones, rebuilds) never loses a live entry.
  for (uint64_t round = 0; round < 20000; ++round) {
    const uint64_t key = 5000 + round;
    ASSERT_TRUE(map.insert(session_handle(key), &values[round % values.size()]));
    ASSERT_EQ(map.erase(session_handle(key)), &values[round % values.size()]);
  }
  for (uint64_t i = 0; i < values.size(); ++i) ASSERT_EQ(map.find(session_handle(i)), &values[i]);
  EXPECT_EQ(map.size(), values.size());
}

TEST(HandleMap, ForEachVisitsLiveEntries) {
  HandleMap<XrSession, int> map;
  int a = 1, b = 2, c = 3;
  map.insert(session_handle(1), &a);
  map.insert(session_handle(2), &b);
  map.insert(session_handle(3), &c);
  map.erase(session_handle(2));
  int sum = 0;
  map.for_each([&](XrSession, int* value) { sum += *value; });
  EXPECT_EQ(sum, 4);
}

// Readers on other threads never see a wrong value for a handle that stays mapped, while a
// writer inserts, erases and rebuilds the table under them.
TEST(HandleMap, ConcurrentReadersDuringWrites) {
  HandleMap<XrSession, int> map;
  std::vector<int> stable(64);
  for (uint64_t i = 0; i < stable.size(); ++i) map.insert(session_handle(i), &stable[i]);
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> wrong{0}, lookups{0};
  std::vector<std::thread> readers;
  for (int t = 0; t < 3; ++t) {
    readers.emplace_back([&] {
      while (!stop.load(std::memory_order_relaxed)) {
        for (uint64_t i = 0; i < stable.size(); ++i) {
          if (map.find(session_handle(i)) != &stable[i]) wrong.fetch_add(1);
          lookups.fetch_add(1, std::memory_order_relaxed);
        }
      }
    });
  }
  // Let the readers get going before the writes start (two cores are shared).
  while (lookups.load() < 1000) std::this_thread::yield();
  int churn_value = 0;
  for (uint64_t round = 0; round < 50000; ++round) {
    map.insert(session_handle(1000 + round), &churn_value);
    if (round >= 8) map.erase(session_handle(1000 + round - 8));
  }
  stop = true;
  for (auto& reader : readers) reader.join();
  EXPECT_EQ(wrong.load(), 0u);
  EXPECT_GT(lookups.load(), 0u);
}

}  // namespace
}  // namespace cubexr::driver
