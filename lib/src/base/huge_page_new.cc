// The replacement global operator new and delete of eocal/huge_page_new.h.
#include "base/huge_page_new.h"

#include <malloc.h>
#include <sys/mman.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>

#include "base/large_array.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define EOCAL_HUGE_PAGE_NEW 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define EOCAL_HUGE_PAGE_NEW 0
#endif
#endif
#ifndef EOCAL_HUGE_PAGE_NEW
#define EOCAL_HUGE_PAGE_NEW 1
#endif

namespace eocal {
#if EOCAL_HUGE_PAGE_NEW
namespace {

using internal::kHugePageBytes;

// The large blocks, live or kept for reuse: few (tens at a time), so a locked table. A block's
// address is 2 MiB aligned; malloc's rarely are, and only those are looked up here.
struct Block {
  void* data;
  size_t bytes;  // mapped
  bool free;     // released, kept for the next block that fits
};
constexpr int kMaxBlocks = 4096;
// Released blocks are kept up to this many bytes in all: a fresh page costs the kernel's zeroing
// and, on a VM, the host's backing again (0.5-1.6 ms per MiB measured here), where a kept one is
// ready. Temporaries of the same size follow one another (a classification's sample, a sample's
// copy, a reader's per-thread buffers).
constexpr size_t kMaxFreeBytes = size_t{32} << 20;
std::mutex blocks_mutex;
Block blocks[kMaxBlocks];
int num_blocks = 0;
size_t live_bytes = 0, free_bytes = 0;
std::atomic<int> recorded{0};

void RemoveLocked(int i) {
  blocks[i] = blocks[--num_blocks];
  recorded.store(num_blocks, std::memory_order_relaxed);
}

// A kept block of at least `bytes` and at most twice that (the smallest), marked live. When none
// fits, null, and every kept block is unmapped first: a new mapping then never adds to the kept
// ones, which therefore do not raise the process's peak memory.
void* Reuse(size_t bytes) {
  std::lock_guard<std::mutex> lock(blocks_mutex);
  Block* best = nullptr;
  for (int i = 0; i < num_blocks; ++i) {
    Block& b = blocks[i];
    if (b.free && b.bytes >= bytes && b.bytes <= 2 * bytes && (!best || b.bytes < best->bytes))
      best = &b;
  }
  if (best == nullptr) {
    for (int i = num_blocks - 1; i >= 0; --i) {
      if (!blocks[i].free) continue;
      munmap(blocks[i].data, blocks[i].bytes);
      free_bytes -= blocks[i].bytes;
      RemoveLocked(i);
    }
    return nullptr;
  }
  best->free = false;
  free_bytes -= best->bytes;
  live_bytes += best->bytes;
  return best->data;
}

bool Record(void* data, size_t bytes) {
  std::lock_guard<std::mutex> lock(blocks_mutex);
  if (num_blocks == kMaxBlocks) return false;
  blocks[num_blocks++] = Block{data, bytes, false};
  live_bytes += bytes;
  recorded.store(num_blocks, std::memory_order_relaxed);
  return true;
}

// Releases the large block at `data`: kept for reuse while the kept ones stay within
// kMaxFreeBytes, else unmapped. False when `data` is not a large block.
bool ReleaseBlock(void* data) {
  size_t unmap = 0;
  {
    std::lock_guard<std::mutex> lock(blocks_mutex);
    int i = 0;
    while (i < num_blocks && (blocks[i].data != data || blocks[i].free)) ++i;
    if (i == num_blocks) return false;
    Block& b = blocks[i];
    live_bytes -= b.bytes;
    if (free_bytes + b.bytes <= kMaxFreeBytes) {
      b.free = true;
      free_bytes += b.bytes;
    } else {
      unmap = b.bytes;
      RemoveLocked(i);
    }
  }
  if (unmap > 0) munmap(data, unmap);
  return true;
}

// A huge-page block of at least n bytes, kept or new; null when the system refuses.
void* MapAligned(size_t n) {
  const size_t bytes = internal::HugePages(n);
  if (void* kept = Reuse(bytes)) return kept;
  void* data = internal::MapHugePageAligned(bytes);
  if (data == nullptr) return nullptr;
  if (!Record(data, bytes)) {
    munmap(data, bytes);
    return nullptr;
  }
  return data;
}

void* TryAllocate(size_t n) {
  if (n >= kHugePageNewThreshold) {
    if (void* p = MapAligned(n)) return p;
  }
  return std::malloc(n == 0 ? 1 : n);
}

void* Allocate(size_t n) {
  for (;;) {
    if (void* p = TryAllocate(n)) return p;
    const std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

void Release(void* p) noexcept {
  if (p == nullptr) return;
  if ((reinterpret_cast<uintptr_t>(p) & (kHugePageBytes - 1)) == 0 &&
      recorded.load(std::memory_order_relaxed) > 0 && ReleaseBlock(p))
    return;
  std::free(p);
}

// The start of malloc's heap on huge pages too: small allocations come from the heap, which
// grows page by page (a 300-observation run faults in some 150 of its pages, a million-observation
// one 1,500). Before main, a chunk of kHeapPrime bytes is taken from the heap (brk), the whole
// 2 MiB pages inside it are advised, and it is freed again without the heap being trimmed: later
// allocations are carved from advised memory. The chunk's start up to the first 2 MiB boundary
// cannot be a huge page (where the heap starts is random): a filler block, never touched beyond
// its header, is left allocated over it, so that the allocations after it start on the boundary
// (a small run's faults then do not depend on where the heap began: 233-310 before). Only
// touched pages are backed. Blocks from kHugePageNewThreshold on keep going to their own mappings
// (operator new above; malloc's own mapping threshold is set to the same size).
constexpr size_t kHeapPrime = size_t{30} << 20;

struct HeapOnHugePages {
  HeapOnHugePages() {
    internal::operator_new_maps_huge_pages.store(true, std::memory_order_relaxed);
    if (mallopt(M_MMAP_THRESHOLD, static_cast<int>(kHeapPrime + (size_t{1} << 20))) != 1) return;
    mallopt(M_TRIM_THRESHOLD, static_cast<int>(4 * kHeapPrime));
    if (void* p = std::malloc(kHeapPrime)) {
      internal::AdviseHugePages(p, kHeapPrime);
      const uintptr_t begin = reinterpret_cast<uintptr_t>(p);
      const uintptr_t boundary = (begin + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
      std::free(p);
      // The filler's chunk starts where p's did (the top of the heap again); its end, and the
      // next chunk's header, at the boundary (malloc's chunk header is 16 bytes).
      if (boundary - begin >= 64) filler = std::malloc(boundary - begin - 16);
    }
    mallopt(M_MMAP_THRESHOLD, static_cast<int>(kHugePageNewThreshold));
  }
  void* filler = nullptr;  // kept for the process's life (reachable: no leak report)
};
HeapOnHugePages heap_on_huge_pages;

}  // namespace
#endif  // EOCAL_HUGE_PAGE_NEW

HugePageNewStats GetHugePageNewStats() {
#if EOCAL_HUGE_PAGE_NEW
  std::lock_guard<std::mutex> lock(blocks_mutex);
  int live_blocks = 0;
  for (int i = 0; i < num_blocks; ++i) live_blocks += !blocks[i].free;
  return HugePageNewStats{live_blocks, live_bytes, free_bytes, true};
#else
  return HugePageNewStats();  // nothing replaced: no large blocks of its own
#endif
}

}  // namespace eocal

#if EOCAL_HUGE_PAGE_NEW
void* operator new(size_t n) { return eocal::Allocate(n); }
void* operator new[](size_t n) { return eocal::Allocate(n); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  try {
    return eocal::Allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept {
  try {
    return eocal::Allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept { eocal::Release(p); }
void operator delete[](void* p) noexcept { eocal::Release(p); }
void operator delete(void* p, size_t) noexcept { eocal::Release(p); }
void operator delete[](void* p, size_t) noexcept { eocal::Release(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { eocal::Release(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { eocal::Release(p); }
#endif
