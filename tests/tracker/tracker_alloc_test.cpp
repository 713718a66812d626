// The tracker's threads allocate nothing per sample or per camera measurement once running: the
// global operator new of this test binary counts the allocations of every thread but the
// test's own (which pushes the measurements into a std::deque).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>

#include "tests/tracker/tracker_test_support.hpp"

// The replacements pair malloc with free on purpose; GCC cannot see that through inlining.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
void* volatile g_sink = nullptr;  // keeps the probe allocation from being optimised away
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
std::thread::id g_test_thread;

void count() {
  if (g_counting.load(std::memory_order_relaxed) && std::this_thread::get_id() != g_test_thread) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace

// Not inlined: GCC's -Wmismatched-new-delete misreads an inlined malloc/free pair.
[[gnu::noinline]] void* operator new(std::size_t size) {
  count();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new(std::size_t size, std::align_val_t align) {
  count();
  const auto a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace cubexr::tracker {
namespace {

using namespace test;

TEST(TrackerAllocations, NoneWhileTrackingOccludedAndBack) {
  g_test_thread = std::this_thread::get_id();
  Rig rig = make_rig(true);
  rig.tracker->start();
  LockStep drive(*rig.tracker, *rig.imu, rig.camera);
  // Warm-up: start-up, alignment (it logs once), first fix, the first frames.
  drive.run(2.0, true);
  ASSERT_EQ(rig.tracker->latest().state, TrackingState::kTracking);
  g_counting = true;
  drive.run(3.0 - 1e-6, true);
  drive.run(3.5, false);  // into inertial-only
  const PoseSnapshot occluded = rig.tracker->latest();
  drive.run(4.0, true);
  g_counting = false;
  EXPECT_EQ(occluded.state, TrackingState::kInertialOnly);
  EXPECT_EQ(rig.tracker->latest().state, TrackingState::kTracking);
  EXPECT_EQ(g_allocations.load(), 0);
  rig.tracker->stop();
  // The counter sees another thread's allocation (the test can fail).
  g_counting = true;
  std::thread probe([] { g_sink = new int(1); });
  probe.join();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 1);
  delete static_cast<int*>(g_sink);
}

}  // namespace
}  // namespace cubexr::tracker
