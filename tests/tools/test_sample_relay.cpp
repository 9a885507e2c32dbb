// tools/sample_relay.hpp: the work runs on another thread, on every sample pushed and in their
// order, across many more blocks than the ring holds; its failure reaches the caller; destroying
// it without finish() does not hang. The generic BlockRelay<T> the same on other elements, and
// NavigatePass's rows written on its thread: the file, the figures and the failures of the rows
// written on the calling thread.

#include "tools/sample_relay.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "config/scenario.hpp"
#include "support/nav_summary_support.hpp"
#include "tools/output_folder.hpp"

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


struct Numbered {
  std::size_t i = 0;
  double twice = 0.0;
};

TEST(BlockRelay, EveryElementInOrderFilledInPlaceAndTheFailureAtEveryFinish) {
  constexpr std::size_t kN = 20 * tools::BlockRelay<Numbered>::kBlocks * tools::BlockRelay<Numbered>::kBlockSamples + 17;
  std::vector<std::size_t> done;
  std::thread::id worker;
  tools::BlockRelay<Numbered> relay([&](const Numbered& e) {
    if (e.twice != 2.0 * static_cast<double>(e.i)) throw std::logic_error("a slot not filled");
    done.push_back(e.i);
    worker = std::this_thread::get_id();
  });
  for (std::size_t i = 0; i < kN; ++i) {
    if (i % 2 == 0) {
      relay.push(Numbered{i, 2.0 * static_cast<double>(i)});
    } else {
      relay.push_with([&](Numbered& slot) { slot = Numbered{i, 2.0 * static_cast<double>(i)}; });
    }
  }
  relay.finish();
  relay.finish();  // again: nothing more, no failure
  ASSERT_EQ(done.size(), kN);
  for (std::size_t i = 0; i < kN; ++i) ASSERT_EQ(done[i], i);
  EXPECT_NE(worker, std::this_thread::get_id());

  tools::BlockRelay<int> failing([](const int& v) {
    if (v == 3) throw std::runtime_error("element 3");
  });
  for (int v = 0; v < 5; ++v) failing.push(v);
  for (int k = 0; k < 2; ++k) {  // finish(), and finish() again, rethrow the work's failure
    try {
      failing.finish();
      ADD_FAILURE() << "no failure";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "element 3");
    }
  }
}

std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// NavigatePass over `src` into DIR/nav.csv; `full`: the file is /dev/full (a symlink to it).
/// Returns the summary; the file's text in `text`.
tools::NavigateSummary navigate_pass(const tools::SampleSource& src, bool threaded, const std::filesystem::path& dir,
                                     bool full, std::string* text) {
  const config::Scenario scenario = config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
  std::filesystem::remove_all(dir);
  tools::OutputFolder folder(dir, "test");
  const std::filesystem::path temp = folder.temp("nav.csv");
  if (full) std::filesystem::create_symlink("/dev/full", temp);
  tools::SampleStream stream(src);
  tools::NavigatePass pass(scenario, stream, src.has_truth(), scenario.prior, folder, "nav.csv", nullptr, threaded);
  while (stream.next()) pass.push(stream);
  tools::NavigateSummary out = pass.finish();
  if (text != nullptr) *text = file_text(temp);
  return out;
}

std::filesystem::path test_dir(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("rins_test_relay_" + std::to_string(::getpid())) / name;
}

TEST(NavigatePassOnASecondThread, TheSameFileAndFiguresAsOnTheCallingThread) {
  const tools::SampleSource src = simulated(300.0);  // with its truth: the error columns and figures
  std::string here, there;
  const tools::NavigateSummary a = navigate_pass(src, false, test_dir("here"), false, &here);
  const tools::NavigateSummary b = navigate_pass(src, true, test_dir("there"), false, &there);
  std::filesystem::remove_all(test_dir(""));
  ASSERT_EQ(a.rows, 6001u);
  EXPECT_EQ(b.rows, a.rows);
  EXPECT_GT(here.size(), 6001u * 100);
  EXPECT_TRUE(here == there) << "the files differ";
  EXPECT_GT(a.max_horizontal_velocity_error_m_s, 0.0);
  test::expect_same_figures(a, b);
}

TEST(NavigatePassOnASecondThread, AWriteFailureIsReportedByFinishAsOnTheCallingThread) {
  const tools::SampleSource src = simulated(300.0);
  std::string messages[2];
  for (const bool threaded : {false, true}) {
    try {
      navigate_pass(src, threaded, test_dir("full"), true, nullptr);
      ADD_FAILURE() << "no failure, threaded " << threaded;
    } catch (const std::runtime_error& e) {
      messages[threaded ? 1 : 0] = e.what();
    }
  }
  std::filesystem::remove_all(test_dir(""));
  EXPECT_NE(messages[0].find("nav.csv.tmp."), std::string::npos) << messages[0];
  EXPECT_NE(messages[0].find(": write failed: No space left on device"), std::string::npos) << messages[0];
  EXPECT_EQ(messages[1], messages[0]);
}

TEST(NavigatePassOnASecondThread, SettleRethrowsTheFailureOfAnEarlierRow) {
  // The error columns asked for (have_truth) without a truth: the row t0 fails, on the calling
  // thread in NavWriter::write (the pass is not built), on the writing thread only later; a
  // failure of the caller after it (as navigate_source does) settles first and gets that failure.
  const config::Scenario scenario = config::load_scenario(std::string(RINS_SOURCE_DIR) + "/config/zhang2015.yaml");
  tools::SampleSource src;
  src.log_path = std::string(RINS_SOURCE_DIR) + "/tests/tools/data/good_short.csv";
  std::string direct, settled;
  for (const bool threaded : {false, true}) {
    std::filesystem::remove_all(test_dir("settle"));
    tools::OutputFolder folder(test_dir("settle"), "test");
    tools::SampleStream stream(src);
    try {
      tools::NavigatePass pass(scenario, stream, /*have_truth=*/true, scenario.prior, folder, "nav.csv", nullptr,
                               threaded);
      EXPECT_TRUE(threaded) << "the pass was built";
      try {
        while (stream.next()) pass.push(stream);
        throw std::runtime_error("the caller's own failure");
      } catch (...) {
        pass.settle();
        throw;
      }
    } catch (const std::logic_error& e) {
      (threaded ? settled : direct) = e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "threaded " << threaded << ": " << e.what();
    }
  }
  std::filesystem::remove_all(test_dir(""));
  EXPECT_NE(direct.find("the error columns need the truth"), std::string::npos) << direct;
  EXPECT_EQ(settled, direct);
}

}  // namespace
}  // namespace rins
