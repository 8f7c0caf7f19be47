#pragma once
// A fixed pool of worker threads that runs `task(i)` for i in [0, n) and waits.
// Work is split into contiguous index blocks per thread; each index is computed by exactly one
// thread with no shared mutable state, so results never depend on the thread count.
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace sapps {

class ThreadPool {
 public:
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return num_threads_; }
  // Runs task(i) for every i in [0, n); the calling thread takes the first block.
  void parallel_for(int n, const std::function<void(int)>& task);

 private:
  void worker_loop(int worker);
  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* task_ = nullptr;
  int n_ = 0;
  long generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
};

}  // namespace sapps
