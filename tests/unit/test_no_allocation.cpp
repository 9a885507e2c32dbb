// The streaming calibration filter allocates nothing per sample: every call of malloc, calloc,
// realloc and aligned_alloc in the process is counted while samples are pushed (this executable
// interposes glibc's allocator, so Eigen's own malloc and operator new inside the rins libraries
// are seen too, without building the libraries with EIGEN_RUNTIME_NO_MALLOC); this file's own
// Eigen code is also guarded by EIGEN_RUNTIME_NO_MALLOC (set on this test target only).

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "support/run_support.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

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
    for (const auto& x : samples) f.push(x);
    const filter::Estimate e = f.estimate();
    Eigen::internal::set_is_malloc_allowed(true);
    const long during = g_allocations.load() - before;
    std::printf("[measured] %zu samples pushed (covariance rate %g Hz): %ld heap allocations\n", samples.size(),
                prop_rate, during);
    EXPECT_EQ(during, 0);
    EXPECT_GT(f.stats().zupt_accepted, 0u);
    EXPECT_TRUE(e.sigma.allFinite());
  }
}

}  // namespace
}  // namespace rins::test
