// A minimal deterministic parallel loop: each index writes only its own output slot, so the
// result does not depend on the number of threads or the schedule. If iterations throw, all
// iterations still run and the exception of the smallest failing index is rethrown (the same
// one a sequential loop would have thrown first).
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace ncsg {

inline int default_threads() {
  unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

template <class F>
void parallel_for(int64_t n, int threads, F&& fn, int64_t grain = 1) {
  if (n <= 0) return;
  if (threads <= 1 || n <= grain) {
    for (int64_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<int64_t> next{0};
  std::mutex mu;
  int64_t err_index = -1;
  std::exception_ptr err;
  auto work = [&]() {
    for (;;) {
      int64_t start = next.fetch_add(grain);
      if (start >= n) break;
      int64_t stop = std::min(n, start + grain);
      for (int64_t i = start; i < stop; ++i) {
        try {
          fn(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(mu);
          if (err_index < 0 || i < err_index) {
            err_index = i;
            err = std::current_exception();
          }
        }
      }
    }
  };
  int nt = static_cast<int>(std::min<int64_t>(threads, (n + grain - 1) / grain));
  std::vector<std::thread> pool;
  pool.reserve(nt - 1);
  for (int t = 1; t < nt; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (err) std::rethrow_exception(err);
}

}  // namespace ncsg
