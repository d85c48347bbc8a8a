// The failures of parallel work, kept rather than thrown through TBB, so that
// the error reported does not depend on the threads (header only).
#pragma once

#include <atomic>
#include <cstddef>
#include <exception>
#include <limits>
#include <mutex>
#include <string>

namespace gtbuild {

/// The failure of the earliest frame of a tbb::parallel_pipeline, kept rather
/// than thrown through TBB: oneTBB 2021.8 does not destroy the items in flight
/// when a stage throws (LeakSanitizer found the frames of a failed sequence
/// leaked), so each stage runs its work through `run`, the stages after a
/// failure pass the frames through untouched, the input stage stops, and the
/// caller rethrows once the pipeline has drained. Keeping the earliest frame's
/// error (not the first in time) makes the message independent of threads.
class PipelineFailure {
 public:
  /// Whether frame `index` is to be passed through: a frame at or after the failed one.
  bool skip(std::size_t index) const { return index >= at_.load(std::memory_order_acquire); }
  /// Run `work` for frame `index` unless skipped; an exception is recorded, not thrown.
  template <class Work>
  void run(std::size_t index, Work&& work) {
    if (skip(index)) return;
    try {
      work();
    } catch (...) {
      record(index, std::current_exception());
    }
  }
  /// After the pipeline: throw the earliest frame's exception, if any.
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void record(std::size_t index, std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (index < at_.load(std::memory_order_relaxed)) {
      error_ = std::move(e);
      at_.store(index, std::memory_order_release);
    }
  }
  std::atomic<std::size_t> at_{std::numeric_limits<std::size_t>::max()};
  std::mutex mutex_;
  std::exception_ptr error_;
};

/// The output error (OutputError: disk full, I/O error) that stops a run, from
/// its parallel work: the one of the smallest sequence id, so that the message
/// does not depend on the threads.
class OutputFailure {
 public:
  bool failed() const { return failed_.load(std::memory_order_acquire); }
  void record(const std::string& id, std::exception_ptr e) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_ || id < id_) {
      id_ = id;
      error_ = std::move(e);
    }
    failed_.store(true, std::memory_order_release);
  }
  std::string message() const {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      if (error_) std::rethrow_exception(error_);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
  /// Throw the recorded error (after the parallel work has ended).
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::atomic<bool> failed_{false};
  mutable std::mutex mutex_;
  std::string id_;
  std::exception_ptr error_;
};

}  // namespace gtbuild
