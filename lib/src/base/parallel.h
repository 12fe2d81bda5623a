// Internal: the one fan-out of the library. RunOnThreads() starts the threads of every parallel
// pass; on it are built ParallelForChunks()/ParallelFor() (contiguous chunks: the solver's
// observations, the robust scale, the residual statistics, the CSV reader) and
// ParallelForEachIndex() (one index at a time, from a shared counter: the surveys of a batch, the
// folds of cross-validation); the ordered output (ordered_chunks.h) runs its workers on it too.
#ifndef EOCAL_SRC_PARALLEL_H_
#define EOCAL_SRC_PARALLEL_H_

#include <alloca.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace eocal {
namespace internal {

// Moves the rest of the calling frame's stack by an amount that differs for each `slot` (modulo
// 4 KiB). Threads started alike have their stack slots at the same addresses modulo 4 KiB; two of
// them on the two hardware threads of one core (as a VM's two vCPUs can be) then stall on each
// other's stores (4K aliasing): a pass over 1e6 observations took 117 ms on two threads and 55 ms
// on one (BM_ResidualStatistics), 29 ms on two with the stacks staggered. A macro: the alloca
// belongs to the frame it is written in, and lasts until that frame returns.
#define EOCAL_STAGGER_STACK(slot)                                                 \
  do {                                                                            \
    void* eocal_stagger = alloca(64 + (static_cast<size_t>(slot) * 1088) % 4096); \
    asm volatile("" : : "r"(eocal_stagger) : "memory");                           \
  } while (false)

// Calls worker(k) for k = 0 .. num_threads - 1, each on its own thread (k = 0 on the calling
// thread; a worker's stack staggered by k), and returns when every call has; at most one thread
// when num_threads < 2. When calls throw, all still finish and the exception of the lowest k is
// rethrown.
// Calls worker(k) in a frame of its own, below the staggered stack of the caller: were it inlined
// into the caller, its locals would sit in the caller's fixed frame, above the alloca, and every
// thread's at the same addresses again (measured: the w-tests on two threads 66 -> 105 ms).
template <typename Worker>
__attribute__((noinline)) void CallBelowTheStagger(Worker& worker, int k) {
  worker(k);
}

template <typename Worker>
void RunOnThreads(int num_threads, Worker worker) {
  num_threads = std::max(1, num_threads);
  std::vector<std::exception_ptr> errors(num_threads);
  auto run = [&](int k) {
    EOCAL_STAGGER_STACK(k);
    try {
      CallBelowTheStagger(worker, k);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < num_threads; ++k) pool.emplace_back(run, k);
  run(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

// Calls fn(i) for every i in [0, n) on up to num_threads threads, each taking the next index when
// it is free (for tasks of unequal length: surveys, folds). An exception is rethrown as
// RunOnThreads() does, once every index has been run.
template <typename Fn>
void ParallelForEachIndex(int n, int num_threads, Fn fn) {
  std::atomic<int> next{0};
  RunOnThreads(std::min(num_threads, n), [&](int) {
    for (int i = next++; i < n; i = next++) fn(i);
  });
}

// How many chunks [0, n) is cut into: at most num_threads, each at least min_per_chunk long.
inline int NumChunks(int n, int num_threads, int min_per_chunk = 10000) {
  return std::max(1, std::min(num_threads, n / std::max(1, min_per_chunk)));
}

// Calls fn(chunk, begin, end) on `chunks` contiguous chunks of [0, n), in parallel (chunk 0 on
// the calling thread). When calls throw, all chunks still finish and the exception of the lowest
// chunk is rethrown (the first error in the order of the data).
template <typename Fn>
void ParallelForChunks(int n, int chunks, Fn fn) {
  chunks = std::max(1, chunks);
  const int size = (n + chunks - 1) / chunks;
  RunOnThreads(chunks, [&](int k) {
    const int begin = std::min(n, k * size), end = std::min(n, begin + size);
    fn(k, begin, end);
  });
}

// Calls fn(begin, end) on up to `num_threads` contiguous chunks of [0, n) of at least 10,000
// elements each, in parallel; small ranges run on the calling thread.
template <typename Fn>
void ParallelFor(int n, int num_threads, Fn fn) {
  ParallelForChunks(n, NumChunks(n, num_threads), [&](int, int begin, int end) { fn(begin, end); });
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_PARALLEL_H_
