#include "core/thread_pool.hpp"

#include <algorithm>

namespace sapps {

ThreadPool::ThreadPool(int num_threads) : num_threads_(std::max(1, num_threads)) {
  for (int w = 1; w < num_threads_; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

static void run_block(int worker, int workers, int n, const std::function<void(int)>& task) {
  const int begin = int(int64_t(n) * worker / workers), end = int(int64_t(n) * (worker + 1) / workers);
  for (int i = begin; i < end; ++i) task(i);
}

void ThreadPool::parallel_for(int n, const std::function<void(int)>& task) {
  if (num_threads_ == 1 || n <= 1) {
    for (int i = 0; i < n; ++i) task(i);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &task;
    n_ = n;
    pending_ = num_threads_ - 1;
    ++generation_;
  }
  wake_.notify_all();
  run_block(0, num_threads_, n, task);
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return pending_ == 0; });
  task_ = nullptr;
}

void ThreadPool::worker_loop(int worker) {
  long seen = 0;
  while (true) {
    const std::function<void(int)>* task;
    int n;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      task = task_;
      n = n_;
    }
    run_block(worker, num_threads_, n, *task);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }
}

}  // namespace sapps
