// A minimal parallel for over an index range, with std::thread.
#ifndef EOCAL_PARALLEL_H_
#define EOCAL_PARALLEL_H_

#include <algorithm>
#include <thread>
#include <vector>

namespace eocal {

// Calls fn(begin, end) on up to `num_threads` contiguous chunks of [0, n), in parallel; small
// ranges run on the calling thread.
template <typename Fn>
void ParallelFor(int n, int num_threads, Fn fn) {
  const int threads = std::max(1, std::min(num_threads, n / 10000));
  if (threads <= 1) {
    fn(0, n);
    return;
  }
  std::vector<std::thread> pool;
  const int chunk = (n + threads - 1) / threads;
  for (int k = 1; k < threads; ++k) {
    const int begin = k * chunk, end = std::min(n, begin + chunk);
    if (begin < end) pool.emplace_back([=, &fn] { fn(begin, end); });
  }
  fn(0, std::min(n, chunk));
  for (std::thread& t : pool) t.join();
}

}  // namespace eocal

#endif  // EOCAL_PARALLEL_H_
