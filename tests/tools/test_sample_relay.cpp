// tools/sample_relay.hpp: the work runs on another thread, on every sample pushed and in their
// order, across many more blocks than the ring holds; its failure reaches the caller; destroying
// it without finish() does not hang.

#include "tools/sample_relay.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "config/scenario.hpp"

namespace rins {
namespace {

tools::SampleSource simulated(double duration_s) {
  config::Scenario s = config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
  s.sim.duration_s = duration_s;
  tools::SampleSource src;
  src.simulation = s.sim;
  return src;
}

constexpr std::size_t kRing = tools::SampleRelay::kBlocks * tools::SampleRelay::kBlockSamples;

TEST(SampleRelay, EverySampleInOrderOnAnotherThread) {
  const tools::SampleSource src = simulated(300.0);  // 6000 samples at 20 Hz: many rings
  tools::SampleStream stream(src);
  std::vector<double> sent, done;
  std::vector<std::size_t> counts;
  std::thread::id worker;
  tools::SampleRelay relay([&](const tools::StreamSample& s) {
    done.push_back(s.sample().t);
    counts.push_back(s.count());
    worker = std::this_thread::get_id();
  });
  while (stream.next()) {
    sent.push_back(stream.sample().t);
    relay.push(stream);
  }
  relay.finish();
  ASSERT_GT(sent.size(), 5 * kRing);
  EXPECT_EQ(done, sent);
  ASSERT_EQ(counts.size(), sent.size());
  for (std::size_t i = 0; i < counts.size(); ++i) ASSERT_EQ(counts[i], i + 2);  // t0 is sample 1
  EXPECT_NE(worker, std::this_thread::get_id());
}

TEST(SampleRelay, TheWorksFailureReachesTheCallerAndStopsTheWork) {
  const tools::SampleSource src = simulated(300.0);
  tools::SampleStream stream(src);
  std::size_t calls = 0;
  tools::SampleRelay relay([&](const tools::StreamSample& s) {
    ++calls;
    if (calls == 700) s.fail_numerical("the test's work", "failing on purpose");
  });
  std::string message;
  std::size_t pushed = 0;
  try {
    while (stream.next()) {
      relay.push(stream);
      ++pushed;
    }
    relay.finish();
  } catch (const std::exception& e) {
    message = e.what();
    try {
      relay.finish();  // the caller's own failure path: the work's failure again
    } catch (const std::exception& again) {
      EXPECT_EQ(std::string(again.what()), message);
    }
  }
  EXPECT_NE(message.find("the test's work at t = 35 s: failing on purpose"), std::string::npos) << message;
  EXPECT_EQ(calls, 700u);               // nothing after the failure
  EXPECT_LT(pushed, 700 + 2 * kRing);   // push() gave up soon after it
}

TEST(SampleRelay, DestroyedWithoutFinishDropsTheRestAndJoins) {
  const tools::SampleSource src = simulated(300.0);
  tools::SampleStream stream(src);
  std::atomic<std::size_t> calls = 0;
  {
    tools::SampleRelay relay([&](const tools::StreamSample&) {
      ++calls;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // far slower than the pushes
    });
    for (std::size_t i = 0; i < 3 * kRing && stream.next(); ++i) relay.push(stream);
  }  // as when the caller throws: no finish(); the ring's last blocks are dropped
  EXPECT_GE(calls.load(), 2 * kRing - tools::SampleRelay::kBlockSamples);  // push() waited for the ring
  EXPECT_LT(calls.load(), 3 * kRing);
}

}  // namespace
}  // namespace rins
