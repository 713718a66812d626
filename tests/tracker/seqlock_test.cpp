// SeqlockSlot: single values, and one writer against several readers: a read is never torn
// (every payload word comes from the same write) and never goes back in time.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "core/tracker/seqlock.hpp"

namespace cubexr::tracker {
namespace {

struct Payload {
  std::array<uint64_t, 24> words{};  // 192 bytes: a write spans several cache lines
};

struct Odd {  // a size that is not a multiple of 8
  int32_t a = 0;
  char b[5] = {};
};

TEST(SeqlockSlot, NothingWrittenReadsFalseAndLeavesTheOutputAlone) {
  SeqlockSlot<Payload> slot;
  Payload out;
  out.words[0] = 42;
  EXPECT_FALSE(slot.try_read(out));
  EXPECT_EQ(out.words[0], 42u);
  EXPECT_EQ(slot.writes(), 0u);
}

TEST(SeqlockSlot, ReadsBackTheLastWrite) {
  SeqlockSlot<Odd> slot;
  Odd v;
  v.a = -7;
  v.b[4] = 'x';
  slot.write(v);
  v.a = 9;
  slot.write(v);
  Odd out;
  ASSERT_TRUE(slot.try_read(out));
  EXPECT_EQ(out.a, 9);
  EXPECT_EQ(out.b[4], 'x');
  EXPECT_EQ(slot.writes(), 2u);
  SeqlockSlot<Odd> initialised(v);
  ASSERT_TRUE(initialised.try_read(out));
  EXPECT_EQ(out.a, 9);
}

TEST(SeqlockSlot, ConcurrentReadersNeverSeeATornOrOlderValue) {
  SeqlockSlot<Payload> slot;
  constexpr uint64_t kWrites = 200000;
  constexpr int kReaders = 3;
  std::atomic<bool> done{false};
  std::atomic<uint64_t> torn{0}, backwards{0}, reads{0}, failed{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < kReaders; ++r) {
    readers.emplace_back([&] {
      uint64_t last = 0, ok = 0, fails = 0;
      Payload p;
      auto check = [&] {
        if (!slot.try_read(p, 8)) {
          ++fails;
          return;
        }
        ++ok;
        for (uint64_t w : p.words) {
          if (w != p.words[0]) {
            torn.fetch_add(1);
            break;
          }
        }
        if (p.words[0] < last) backwards.fetch_add(1);
        last = p.words[0];
      };
      while (!done.load(std::memory_order_acquire)) check();
      check();
      reads.fetch_add(ok);
      failed.fetch_add(fails);
      // After the writer finished, the last value is there.
      ASSERT_TRUE(slot.try_read(p));
      EXPECT_EQ(p.words[0], kWrites);
    });
  }
  std::thread writer([&] {
    Payload p;
    for (uint64_t i = 1; i <= kWrites; ++i) {
      p.words.fill(i);
      slot.write(p);
    }
    done.store(true, std::memory_order_release);
  });
  writer.join();
  for (auto& t : readers) t.join();
  EXPECT_EQ(torn.load(), 0u);
  EXPECT_EQ(backwards.load(), 0u);
  EXPECT_GT(reads.load(), 0u);
  EXPECT_EQ(slot.writes(), kWrites);
  std::printf("reads %llu, given up after 8 tries %llu\n",
              static_cast<unsigned long long>(reads.load()),
              static_cast<unsigned long long>(failed.load()));
}

}  // namespace
}  // namespace cubexr::tracker
