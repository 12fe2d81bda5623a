// Internal: memory for millions of elements with few page faults. LargeArray, a fixed-size array
// backed by an anonymous mapping aligned to 2 MiB with transparent huge pages requested
// (MapHugePageAligned, or the allocation policy's operator new when it is linked), its elements
// constructed by the caller (Emplace) in parallel (T trivially destructible); and for
// std::vectors, huge pages for reserved room (AdviseHugePages) and its pages touched on every
// thread before a serial fill (ReserveLarge).
#ifndef EOCAL_SRC_LARGE_ARRAY_H_
#define EOCAL_SRC_LARGE_ARRAY_H_

#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>
#include <vector>

#include "base/parallel.h"

namespace eocal {
namespace internal {

// The size of a transparent huge page (x86-64 and arm64 with 4 KiB base pages).
inline constexpr size_t kHugePageBytes = size_t{1} << 21;

// Asks for transparent huge pages on the whole 2 MiB pages inside [data, data + bytes) (memory
// not yet touched, e.g. just reserved by a std::vector): fewer page faults when it is filled.
inline void AdviseHugePages(const void* data, size_t bytes) {
  constexpr uintptr_t kHuge = kHugePageBytes;
  if (bytes < 2 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// A mapping of `bytes` (a multiple of 2 MiB: HugePages()) that starts on a 2 MiB boundary (the
// surplus of a larger mapping returned), transparent huge pages requested; null when the system
// refuses. Unmapped with munmap(data, bytes). Every page of it can then be huge: the kernel puts
// a huge page only where a whole aligned 2 MiB lies inside the mapping, so a mapping that is not
// aligned, or not a multiple, keeps its ends on small pages (on a VM each small page's fault
// costs 10-20 us, 3 ms per MiB; a huge page about 0.07 ms per MiB once the host backs it).
inline void* MapHugePageAligned(size_t bytes) {
  void* p = mmap(nullptr, bytes + kHugePageBytes, PROT_READ | PROT_WRITE,
                 MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) return nullptr;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(p);
  const uintptr_t aligned = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  if (aligned > begin) munmap(p, aligned - begin);
  const uintptr_t end = begin + bytes + kHugePageBytes;
  if (end > aligned + bytes)
    munmap(reinterpret_cast<void*>(aligned + bytes), end - aligned - bytes);
  void* data = reinterpret_cast<void*>(aligned);
  madvise(data, bytes, MADV_HUGEPAGE);
  return data;
}

// True when the process's global operator new is eocal's allocation policy (eocal/huge_page_new.h,
// which sets it before main): its large blocks are then such mappings already, and a released
// one is kept for the next block that fits (no fresh pages), so LargeArray takes its memory from
// operator new instead of mapping its own.
inline std::atomic<bool> operator_new_maps_huge_pages{false};

// `bytes` rounded up to whole 2 MiB pages.
inline size_t HugePages(size_t bytes) {
  return (bytes + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
}

// Writes a zero byte to every 4 KiB page of [data, data + bytes) on up to num_threads threads:
// allocated memory not yet touched (e.g. a std::vector's reserved capacity) gets its pages now,
// the kernel's zeroing of them shared between the threads, where the single-threaded code that
// fills it would take every page fault itself (on this kind of VM a fresh 2 MiB page can cost
// milliseconds). Small ranges are left alone.
inline void TouchPagesInParallel(void* data, size_t bytes, int num_threads) {
  constexpr size_t kPage = 4096;
  if (bytes < (size_t{8} << 20) || num_threads <= 1) return;
  char* const begin = static_cast<char*>(data);
  const int pages = static_cast<int>((bytes + kPage - 1) / kPage);
  ParallelForChunks(pages, num_threads, [&](int, int first, int last) {
    for (int p = first; p < last; ++p) *reinterpret_cast<volatile char*>(begin + p * kPage) = 0;
  });
}

// Room for n elements in *v (empty or smaller) before a serial fill (resize(), assign()): large
// ones on huge pages, their pages touched on up to num_threads threads first.
template <typename T>
void ReserveLarge(std::vector<T>* v, size_t n, int num_threads) {
  if (v->capacity() >= n) return;
  v->reserve(n);
  AdviseHugePages(v->data(), n * sizeof(T));
  TouchPagesInParallel(v->data(), n * sizeof(T), num_threads);
}

template <typename T>
class LargeArray {
  static_assert(std::is_trivially_destructible<T>::value,
                "LargeArray holds trivially destructible types");

 public:
  explicit LargeArray(size_t n) : size_(n) {
    bytes_ = std::max<size_t>(n * sizeof(T), 1);
    if (bytes_ >= (size_t{1} << 20) &&
        !operator_new_maps_huge_pages.load(std::memory_order_relaxed)) {
      bytes_ = HugePages(bytes_);
      if (void* p = MapHugePageAligned(bytes_)) {
        data_ = static_cast<T*>(p);
        mapped_ = true;
        return;
      }
    }
    data_ = static_cast<T*>(::operator new(bytes_));
  }
  ~LargeArray() {
    if (mapped_) {
      munmap(data_, bytes_);
    } else {
      ::operator delete(data_);
    }
  }
  LargeArray(const LargeArray&) = delete;
  LargeArray& operator=(const LargeArray&) = delete;

  // Constructs element i (placement new); every element must be constructed before it is read.
  void Emplace(size_t i, const T& value) { new (data_ + i) T(value); }
  const T& operator[](size_t i) const { return data_[i]; }
  size_t size() const { return size_; }
  // Raw storage, e.g. to sort constructed elements in place.
  T* data() { return data_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

 private:
  T* data_ = nullptr;
  size_t size_ = 0;
  size_t bytes_ = 0;
  bool mapped_ = false;
};

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_LARGE_ARRAY_H_
