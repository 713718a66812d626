// GripForce allocates nothing per sample: global operator new is counted while a sample stream
// (with stale channels, clicks and rejected samples) goes through update() and evaluate().
#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <new>

#include "core/force/grip_force.hpp"

namespace {
thread_local bool counting = false;
thread_local long allocations = 0;
}  // namespace

// Not inlined: GCC's -Wmismatched-new-delete misreads an inlined malloc/free pair.
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (counting) ++allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cubexr::force {
namespace {

TEST(GripForceAllocation, NoAllocationPerSample) {
  GripForceParams params;
  params.tau_s = 0.02;
  GripForce grip(params);
  const FsrDivider divider;
  const FsrCalibration cal;
  counting = true;
  int clicks = 0;
  bool last = false;
  for (int i = 0; i < 20000; ++i) {
    protocol::ForceSample s;
    s.host_time_ns = static_cast<int64_t>(i) * 1'000'000;
    s.channel = static_cast<uint8_t>(i % 4);  // channel 3: auxiliary, ignored
    const double grip_n = (i / 500) % 2 == 0 ? 3.0 : 18.0;
    s.volts = divider.voltage_v(cal.resistance_ohm(grip_n / 3.0));
    if (i % 97 == 0) s.volts = std::numeric_limits<double>::quiet_NaN();  // rejected
    if ((i / 3000) % 2 == 1 && s.channel == 2) continue;                   // channel 2 goes stale
    grip.update(s);
    if (grip.output().click != last) ++clicks;
    last = grip.output().click;
    grip.evaluate(s.host_time_ns + 500'000);
  }
  counting = false;
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(clicks, 10);  // the stream did exercise the click
  EXPECT_GT(grip.rejected(), 0u);
  // The counter does see an allocation (a direct call cannot be elided).
  counting = true;
  ::operator delete(::operator new(16));
  counting = false;
  EXPECT_EQ(allocations, 1);
}

}  // namespace
}  // namespace cubexr::force
