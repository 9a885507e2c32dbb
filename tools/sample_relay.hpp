#pragma once
// A second thread for work over the elements of a pass (calibrate: the passes beside the filter
// over the samples; navigate_source: the writing of its rows), fed in order through a bounded ring
// of blocks.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "tools/pipeline.hpp"

namespace rins::tools {

/// Runs `work` on every element (a T: default-constructible, copy-assignable) handed to it by
/// push(), in order, on a second thread. push() copies the element into a block; full blocks go
/// to the thread through a ring of kBlocks, and push() waits while the ring is full: the memory is
/// bounded, whatever the run's length. The first failure of `work` (an exception) stops it:
/// push() rethrows it once it is known, finish() surely (and again when called again). Until
/// finish() returns, the work must touch nothing that the calling thread touches.
template <class T, std::size_t BlockElements = 256>
class BlockRelay {
 public:
  static constexpr std::size_t kBlockSamples = BlockElements, kBlocks = 4;  // elements per block, blocks

  explicit BlockRelay(std::function<void(const T&)> work)
      : work_(std::move(work)), blocks_(kBlocks, std::vector<T>(kBlockSamples)), thread_([this] { run(); }) {}
  BlockRelay(const BlockRelay&) = delete;
  BlockRelay& operator=(const BlockRelay&) = delete;
  /// Without finish() (the caller's own failure): drops what was not done and joins the thread.
  ~BlockRelay() {
    if (!thread_.joinable()) return;
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    data_.notify_one();
    thread_.join();
  }

  void push(const T& s) {
    push_with([&](T& slot) { slot = s; });
  }
  /// As push(), the element filled in place by `fill(T&)` (the slot holds an older element).
  template <class F>
  void push_with(F&& fill) {
    if (fill_ == 0) {  // the block at write_ must be free
      std::unique_lock lock(mutex_);
      space_.wait(lock, [&] { return filled_ < kBlocks || error_; });
      if (error_) std::rethrow_exception(error_);
    }
    fill(blocks_[write_][fill_++]);
    if (fill_ == kBlockSamples) hand_over();
  }
  /// Waits until every sample pushed is done; rethrows the work's failure.
  void finish() {
    if (!thread_.joinable()) {  // finished before
      if (error_) std::rethrow_exception(error_);
      return;
    }
    if (fill_ > 0) hand_over();
    {
      const std::lock_guard lock(mutex_);
      done_ = true;
    }
    data_.notify_one();
    thread_.join();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void hand_over() {
    {
      const std::lock_guard lock(mutex_);
      sizes_[write_] = fill_;
      ++filled_;
    }
    data_.notify_one();
    write_ = (write_ + 1) % kBlocks;
    fill_ = 0;
  }
  void run() {
    bool failed = false;
    for (std::size_t read = 0;; read = (read + 1) % kBlocks) {
      std::size_t n = 0;
      {
        std::unique_lock lock(mutex_);
        data_.wait(lock, [&] { return filled_ > 0 || done_ || stop_; });
        if (stop_ || filled_ == 0) return;  // stopped, or done and nothing left
        n = sizes_[read];
      }
      if (!failed) {
        try {
          for (std::size_t i = 0; i < n; ++i) work_(blocks_[read][i]);
        } catch (...) {
          failed = true;
          const std::lock_guard lock(mutex_);
          error_ = std::current_exception();
        }
      }
      {
        const std::lock_guard lock(mutex_);
        --filled_;
      }
      space_.notify_one();
    }
  }

  std::function<void(const T&)> work_;
  std::vector<std::vector<T>> blocks_;
  std::size_t sizes_[kBlocks] = {};
  std::size_t write_ = 0, fill_ = 0;  // the calling thread's block and its samples so far
  std::mutex mutex_;                  // guards filled_, sizes_, done_, stop_, error_
  std::condition_variable data_, space_;
  std::size_t filled_ = 0;  // blocks handed over and not yet done: [read, read + filled_) of the ring
  bool done_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the rest is built
};

/// The relay of calibrate's passes beside the filter: push() copies the stream's current sample
/// (a StreamSample: the sample, its truth, the samples bridged before it and its place in the
/// log).
using SampleRelay = BlockRelay<StreamSample>;

}  // namespace rins::tools
