// Internal: text produced in chunks on several threads and handed to a sink in order (the
// streamed residuals of the JSON and the CSV): the sink writes chunk k while the workers format
// the chunks after it, at most 2 per thread ahead.
#ifndef EOCAL_SRC_ORDERED_CHUNKS_H_
#define EOCAL_SRC_ORDERED_CHUNKS_H_

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "base/parallel.h"

namespace eocal {
namespace internal {

// Calls format(begin, end, &text) for the chunks [k * per_chunk, ...) of [0, n) on up to
// num_threads worker threads and sink(text) for each chunk in order, on the calling thread. An
// exception of format or sink stops the work and is rethrown (the first in chunk order for
// format).
inline void FormatChunksInOrder(size_t n, size_t per_chunk, int num_threads,
                                const std::function<void(size_t, size_t, std::string*)>& format,
                                const std::function<void(std::string_view)>& sink) {
  const size_t chunks = (n + per_chunk - 1) / per_chunk;
  if (num_threads <= 1 || chunks <= 1) {
    std::string text;
    for (size_t k = 0; k < chunks; ++k) {
      text.clear();
      format(k * per_chunk, std::min(n, (k + 1) * per_chunk), &text);
      sink(text);
    }
    return;
  }
  const size_t threads = std::min<size_t>(num_threads, chunks);
  const size_t slots = 2 * threads;  // chunk k goes to slot k % slots
  struct Slot {
    std::string text;
    size_t chunk = 0;
    bool ready = false;
    std::exception_ptr error;
  };
  std::vector<Slot> slot(slots);
  std::mutex mu;
  std::condition_variable changed;
  size_t next_to_format = 0, next_to_sink = 0;
  bool stop = false;
  auto work = [&](int) {
    while (true) {
      size_t k;
      {
        std::unique_lock<std::mutex> lock(mu);
        // A slot is free when the chunk that used it last has been sunk.
        changed.wait(lock, [&] {
          return stop || next_to_format >= chunks || next_to_format < next_to_sink + slots;
        });
        if (stop || next_to_format >= chunks) return;
        k = next_to_format++;
      }
      Slot& s = slot[k % slots];
      std::exception_ptr error;
      std::string text = std::move(s.text);
      text.clear();
      try {
        format(k * per_chunk, std::min(n, (k + 1) * per_chunk), &text);
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mu);
      s.text = std::move(text);
      s.chunk = k;
      s.error = error;
      s.ready = true;
      changed.notify_all();
    }
  };
  // The calling thread (k = 0) sinks the chunks in order; the others format them.
  std::exception_ptr failure;
  auto sink_in_order = [&] {
    for (size_t k = 0; k < chunks && !failure; ++k) {
      Slot& s = slot[k % slots];
      std::string text;
      {
        std::unique_lock<std::mutex> lock(mu);
        changed.wait(lock, [&] { return s.ready && s.chunk == k; });
        failure = s.error;
        text = std::move(s.text);
      }
      if (!failure) {
        try {
          sink(text);
        } catch (...) {
          failure = std::current_exception();
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      s.text = std::move(text);  // reuse the buffer
      s.ready = false;
      ++next_to_sink;
      if (failure) stop = true;
      changed.notify_all();
    }
  };
  RunOnThreads(static_cast<int>(threads) + 1, [&](int k) {
    if (k == 0)
      sink_in_order();
    else
      work(k);
  });
  if (failure) std::rethrow_exception(failure);
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_ORDERED_CHUNKS_H_
