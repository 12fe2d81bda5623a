// Internal: the one parallel-for of the library (the solver's observations, the robust scale, the
// residual statistics and the CSV reader), with std::thread.
#ifndef EOCAL_SRC_PARALLEL_H_
#define EOCAL_SRC_PARALLEL_H_

#include <alloca.h>

#include <algorithm>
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
  std::vector<std::exception_ptr> errors(chunks);
  auto run = [&](int k) {
    EOCAL_STAGGER_STACK(k);
    const int begin = std::min(n, k * size), end = std::min(n, begin + size);
    try {
      fn(k, begin, end);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < chunks; ++k) pool.emplace_back(run, k);
  run(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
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
