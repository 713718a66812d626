// add_imu (and add_camera) allocate nothing: the global operator new of this test binary counts
// the allocations made while counting is switched on.
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

#include "core/fusion/seed_fusion.hpp"
#include "tests/fusion/fusion_scenario.hpp"

namespace {
bool g_counting = false;
long g_allocations = 0;
void* volatile g_sink = nullptr;  // keeps the probe allocation from being optimised away
}  // namespace

// Not inlined: GCC's -Wmismatched-new-delete misreads an inlined malloc/free pair.
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cubexr::fusion {
namespace {

// Forwards to the fusion with the allocation counter on around each call only (the scenario's
// own std::function and bookkeeping are not counted).
class CountingFusion final : public PoseFusion {
 public:
  explicit CountingFusion(SeedFusion& inner) : inner_(inner) {}
  std::string_view name() const override { return inner_.name(); }
  bool add_imu(const ImuSample& s) override {
    g_counting = true;
    const bool used = inner_.add_imu(s);
    g_counting = false;
    return used;
  }
  bool add_camera(const CameraPose& c) override {
    g_counting = true;
    const bool applied = inner_.add_camera(c);
    g_counting = false;
    return applied;
  }
  FusedPose pose() const override { return inner_.pose(); }
  FusedPose predict(int64_t t_ns) const override { return inner_.predict(t_ns); }
  FusionStats stats() const override { return inner_.stats(); }
  void reset() override { inner_.reset(); }

 private:
  SeedFusion& inner_;
};

TEST(SeedFusionAllocation, AddImuAndAddCameraAllocateNothing) {
  test::Scenario sc;
  sc.duration_s = 3.0;
  sc.still = true;  // rest: the bias buffer fills and updates the bias too
  sc.acc_noise_m_s2 = 0.05;
  sc.occlusion_start_s = 2.0;
  sc.occlusion_end_s = 2.4;
  FusionSetup setup;
  setup.T_I_M = sc.T_I_M;
  SeedFusion fusion(setup);
  CountingFusion counting(fusion);
  g_allocations = 0;
  test::run_scenario(counting, sc, [](const test::Step&) {});
  // A clock jump and a restart allocate nothing either.
  ImuSample s;
  s.t_ns = test::sample_time_ns(10'000, 1000.0);
  s.acc_m_s2 = Eigen::Vector3d(0.0, 0.0, 9.81);
  counting.add_imu(s);
  EXPECT_EQ(fusion.stats().clock_jumps, 1u);
  EXPECT_GT(fusion.stats().camera_applied, 50u);
  EXPECT_FALSE(fusion.accel_bias_m_s2().isZero());  // the bias path ran
  EXPECT_EQ(g_allocations, 0);
  // The counter works: an allocation while counting is seen.
  g_counting = true;
  g_sink = ::operator new(16);
  g_counting = false;
  ::operator delete(g_sink);
  EXPECT_EQ(g_allocations, 1);
}

}  // namespace
}  // namespace cubexr::fusion
