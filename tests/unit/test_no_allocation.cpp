// The streaming calibration filter allocates nothing per sample: checked with Eigen's
// EIGEN_RUNTIME_NO_MALLOC guard (every rins library is built with it) and by counting every
// call of the global operator new while samples are pushed.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "support/run_support.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace rins::test {
namespace {

TEST(NoAllocation, TheCounterSeesAllocations) {
  const long before = g_allocations.load();
  std::vector<double>* v = new std::vector<double>(100);
  EXPECT_GE(g_allocations.load() - before, 2);
  delete v;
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

}  // namespace
}  // namespace rins::test
