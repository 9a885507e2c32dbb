// The streaming calibration filter allocates nothing per sample: every call of malloc, calloc,
// realloc and aligned_alloc in the process is counted while samples are pushed (this executable
// interposes glibc's allocator, so Eigen's own malloc and operator new inside the rins libraries
// are seen too, without building the libraries with EIGEN_RUNTIME_NO_MALLOC); this file's own
// Eigen code is also guarded by EIGEN_RUNTIME_NO_MALLOC (set on this test target only).

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include "support/run_support.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

#if defined(__SANITIZE_ADDRESS__)
#define RINS_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RINS_ASAN 1
#endif
#endif

#ifdef RINS_ASAN
// AddressSanitizer owns malloc (-DRINS_SANITIZE=address): count through its allocation hook,
// which sees every malloc, calloc, realloc, aligned allocation and operator new of the process.
// (declared here: GCC does not install <sanitizer/allocator_interface.h>)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void count_allocation(const volatile void*, std::size_t) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
}
[[maybe_unused]] const int g_hook_installed = __sanitizer_install_malloc_and_free_hooks(count_allocation, nullptr);
}  // namespace
#else
// glibc's own entry points, which the interposed functions below forward to.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : 12;  // ENOMEM
}
}

#endif

namespace rins::test {
namespace {

TEST(NoAllocation, TheCounterSeesAllocations) {
  const long before = g_allocations.load();
  std::vector<double>* v = new std::vector<double>(100);
  EXPECT_GE(g_allocations.load() - before, 2);
  delete v;
  // Eigen's heap path (plain malloc inside Eigen's aligned allocator) is counted as well.
  const long before_eigen = g_allocations.load();
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(40, 40);
  EXPECT_GE(g_allocations.load() - before_eigen, 1);
  EXPECT_EQ(m.trace(), 40.0);
}

TEST(NoAllocation, PushAllocatesNothing) {
  for (double prop_rate : {0.0, 10.0}) {
    config::Scenario s = load_shipped("zhang2015");
    s.sim.duration_s = 1300.0;  // two flips: every code path of the filter
    s.filter.propagation_rate_hz = prop_rate;
    s.filter.known_position = true;
    models::Simulator sim(s.sim);
    std::vector<models::ImuSample> samples;
    models::ImuSample sample;
    models::TruthState truth;
    while (sim.next(sample, truth)) samples.push_back(sample);
    filter::CalibrationFilter f(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);

    const long before = g_allocations.load();
    Eigen::internal::set_is_malloc_allowed(false);
    std::size_t refused = 0;
    for (const auto& x : samples) refused += !filter::consumed(f.push(x));
    const filter::Estimate e = f.estimate();
    Eigen::internal::set_is_malloc_allowed(true);
    const long during = g_allocations.load() - before;
    std::printf("[measured] %zu samples pushed (covariance rate %g Hz): %ld heap allocations\n", samples.size(),
                prop_rate, during);
    EXPECT_EQ(during, 0);
    EXPECT_EQ(refused, 0u);
    EXPECT_GT(f.stats().zupt_accepted, 0u);
    EXPECT_TRUE(e.sigma.allFinite());
  }
}

// The host-facing calls allocate nothing either, also when they refuse an input: the stationarity
// flag, velocity and position fixes (accepted, gated out, refused), refused samples (NaN, time
// not increasing) and a sample that makes the covariance unhealthy.
TEST(NoAllocation, HostCallsAndRefusalsAllocateNothing) {
  config::Scenario s = load_shipped("zhang2015");
  s.sim.duration_s = 700.0;  // the first flip
  s.sim.bump = models::BaseMotion{300.0, 10.0, 0.5, 0.2, Eigen::Vector3d(1.0, 0.0, 0.0)};
  models::Simulator sim(s.sim);
  std::vector<models::ImuSample> samples;
  std::vector<models::TruthState> truths;
  models::ImuSample sample;
  models::TruthState truth;
  while (sim.next(sample, truth)) {
    samples.push_back(sample);
    truths.push_back(truth);
  }
  filter::CalibrationFilter f(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);
  filter::CalibrationFilter broken(s.filter, initial_state(s, sim), sim.initial_sample(), s.prior, s.sim.site.position);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  models::ImuSample nan_sample = samples[0];
  nan_sample.dtheta.x() = nan;
  models::ImuSample huge = samples[0], huge_next = samples[1];
  huge.dvel.setConstant(1e300);  // finite, but overflows the covariance at the next propagation
  huge_next.dvel.setConstant(1e300);
  models::Geodetic far = s.sim.site.position;
  far.height_m += 100.0;

  std::size_t refused = 0, applied = 0, gated = 0;
  bool nan_refused = true, time_refused = true, invalid_refused = true;
  filter::PushStatus unhealthy = filter::PushStatus::Ok;
  const long before = g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double t = samples[k].t;
    const bool moving = t >= 299.5 && t <= 310.5;
    f.set_stationary(!moving);
    refused += !filter::consumed(f.push(samples[k]));
    if (k % 2 == 1 && moving) applied += filter::applied(f.update_velocity(truths[k].v_n, Eigen::Vector3d::Constant(0.01)));
    if (k % 20 == 0) applied += filter::applied(f.update_position(truths[k].position, Eigen::Vector3d::Constant(0.1)));
    if (k == 1000) {
      nan_sample.t = t + 0.01;
      nan_refused &= f.push(nan_sample) == filter::PushStatus::NonFiniteSample;
      time_refused &= f.push(samples[k]) == filter::PushStatus::TimeNotIncreasing;
      invalid_refused &= f.update_velocity(Eigen::Vector3d::Constant(nan), Eigen::Vector3d::Constant(0.01)) ==
                         filter::UpdateStatus::NonFiniteInput;
      invalid_refused &= f.update_position(truths[k].position, Eigen::Vector3d::Zero()) == filter::UpdateStatus::InvalidSigma;
      gated += f.update_position(far, Eigen::Vector3d::Constant(0.1)) == filter::UpdateStatus::GateRejected;
    }
  }
  const filter::PushStatus huge_status = broken.push(huge);  // no covariance epoch yet at 10 Hz
  unhealthy = broken.push(huge_next);
  const filter::Estimate e = f.estimate();
  Eigen::internal::set_is_malloc_allowed(true);
  const long during = g_allocations.load() - before;
  std::printf("[measured] %zu samples, %zu fixes applied, refusals and an unhealthy covariance (%s): %ld heap allocations\n",
              samples.size(), applied, filter::to_string(unhealthy), during);
  EXPECT_EQ(during, 0);
  EXPECT_EQ(refused, 0u);
  EXPECT_TRUE(nan_refused);
  EXPECT_TRUE(time_refused);
  EXPECT_TRUE(invalid_refused);
  EXPECT_EQ(gated, 1u);
  EXPECT_GT(applied, 100u);
  EXPECT_TRUE(filter::consumed(huge_status));
  EXPECT_EQ(unhealthy, filter::PushStatus::CovarianceUnhealthy);
  EXPECT_TRUE(broken.last_health().failed);
  EXPECT_GT(f.stats().zupt_not_stationary, 100u);
  EXPECT_EQ(f.stats().health_failures, 0u) << f.health_message();
  EXPECT_TRUE(e.sigma.allFinite());
  std::printf("[measured] the unhealthy record: %s\n", broken.health_message().c_str());
}

}  // namespace
}  // namespace rins::test
