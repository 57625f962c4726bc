// A deterministic parallel loop on a work-stealing scheduler (oneTBB): each index writes only
// its own output slot, so the result does not depend on the number of threads or the
// schedule. If iterations throw, all iterations still run and the exception of the smallest
// failing index is rethrown (the same one a sequential loop would have thrown first).
//
// Why work stealing: phases end at barriers, and on a loaded machine a thread may lose its
// core for a whole time slice. With a fixed split, or with threads created per loop that the
// caller must join, everyone waits for it. Here the range is split recursively into tasks;
// idle threads steal the unstarted halves, and the caller never waits for a thread that has
// not started any work: it only waits for the pieces in progress (at most `grain` indices
// each). One arena per thread count is kept for the process (threads stay pooled between
// loops, so a loop costs no thread creation); nested loops run in the same arena.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

namespace ncsg {

inline int default_threads() {
  unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

// The process-wide arena of `threads` slots (created on first use, never destroyed before
// exit: loops of one evaluation and of later ones reuse its threads).
inline tbb::task_arena& arena_for(int threads) {
  static std::mutex mu;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::lock_guard<std::mutex> lock(mu);
  auto& a = arenas[threads];
  if (!a) a = std::make_unique<tbb::task_arena>(threads);
  return *a;
}

// Run f (which starts parallel work) with `threads` threads: directly when already in an
// arena of that size (nested loops, or the process's default arena), else in arena_for.
template <class F>
void in_arena(int threads, F&& f) {
  if (tbb::this_task_arena::max_concurrency() == threads) f();
  else arena_for(threads).execute(f);
}

template <class F>
void parallel_for(int64_t n, int threads, F&& fn, int64_t grain = 1) {
  if (n <= 0) return;
  if (threads <= 1 || n <= grain) {
    for (int64_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::mutex mu;
  int64_t err_index = -1;
  std::exception_ptr err;
  auto body = [&](const tbb::blocked_range<int64_t>& r) {
    for (int64_t i = r.begin(); i < r.end(); ++i) {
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
  };
  tbb::blocked_range<int64_t> range(0, n, static_cast<size_t>(std::max<int64_t>(1, grain)));
  in_arena(threads, [&] { tbb::parallel_for(range, body, tbb::auto_partitioner()); });
  if (err) std::rethrow_exception(err);
}

// Free v's memory now (clear() keeps its capacity until v goes out of scope): a phase's
// data is not kept through the phases after it.
template <class V>
void release(V& v) {
  V().swap(v);
}

// Free the elements of v (each owning heap memory) on `threads` threads, then v itself: the
// destructors of many small containers are otherwise a serial tail after the last phase.
template <class V>
void parallel_release(V& v, int threads) {
  parallel_for(static_cast<int64_t>(v.size()), threads,
               [&](int64_t i) { v[static_cast<size_t>(i)] = typename V::value_type(); }, 256);
  release(v);
}

// Give the heap's free pages back to the system (glibc; elsewhere nothing): the many small
// blocks a phase freed stay resident otherwise, and the next phase's large arrays are new
// pages on top of them.
inline void return_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

// Sort v (elements with a strict total order, so the result is the one std::sort gives).
template <class V>
void parallel_sort(V& v, int threads) {
  if (threads <= 1 || v.size() < 4096) {
    std::sort(v.begin(), v.end());
    return;
  }
  in_arena(threads, [&] { tbb::parallel_sort(v.begin(), v.end()); });
}

// The same with a comparator (a strict total order on the elements that can differ: equal
// elements are indistinguishable, so the result does not depend on the schedule).
template <class V, class Less>
void parallel_sort(V& v, int threads, Less less) {
  if (threads <= 1 || v.size() < 4096) {
    std::sort(v.begin(), v.end(), less);
    return;
  }
  in_arena(threads, [&] { tbb::parallel_sort(v.begin(), v.end(), less); });
}

}  // namespace ncsg
