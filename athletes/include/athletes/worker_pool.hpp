#pragma once
// A fixed set of worker threads that split a loop over [0, n) into contiguous chunks, one per
// thread (the calling thread takes the first). The split depends only on n and the thread count
// and each index is handled by exactly one thread, so work whose iterations are independent gives
// the same results whatever the thread count.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace athletes {

class WorkerPool {
 public:
  /// `threads` ≥ 1 in all, the calling thread included (1: no extra thread, loops run inline).
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// Calls body(begin, end) on disjoint chunks covering [0, n), in parallel, and returns when all
  /// are done. The first exception thrown by a chunk is rethrown here (after every chunk ended).
  void parallel_for(std::int64_t n, const std::function<void(std::int64_t, std::int64_t)>& body);

 private:
  void work(int index);
  void run_chunk(int index);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  std::atomic<std::uint64_t> generation_{0};  // bumped per loop (and at shutdown)
  std::atomic<int> pending_{0};               // workers still running the current loop
  bool stopping_ = false;
  std::int64_t n_ = 0;
  const std::function<void(std::int64_t, std::int64_t)>* body_ = nullptr;
  std::exception_ptr error_;
};

}  // namespace athletes
