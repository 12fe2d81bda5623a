// A process's allocation policy for large blocks: linking the `eocal_huge_page_new` object
// library into an executable replaces the global operator new and delete there, so that every
// allocation of at least kHugePageNewThreshold bytes (std::vector, std::string, Eigen and Ceres
// containers alike) gets its own mapping aligned to 2 MiB with transparent huge pages requested
// (madvise MADV_HUGEPAGE); smaller ones go to malloc as usual.
//
// Why: a fresh 4 KiB page is one page fault, and on a virtual machine a fault can cost 10-20 us
// (3 ms per MiB measured on the 2-core CI machines), where a huge page costs about 0.07 ms per MiB
// once the host backs it. A million-observation calibration touches some 250 MB of fresh memory.
// malloc's own large mappings are not aligned, so most of their pages stay small.
//
// The eocal command links it; the library does not (an application keeps its own allocator).
// In sanitizer builds the object library replaces nothing (the sanitizers replace operator new
// themselves).
#ifndef EOCAL_HUGE_PAGE_NEW_H_
#define EOCAL_HUGE_PAGE_NEW_H_

#include <cstddef>

namespace eocal {

// Allocations from this size on (bytes) get their own huge-page mapping.
inline constexpr size_t kHugePageNewThreshold = size_t{1} << 20;

// The large blocks live now (for tests): their count and mapped bytes; and the bytes of released
// ones kept for reuse (at most 32 MiB in all: a kept block is ready, a fresh one costs the
// kernel's zeroing and the host's backing again).
struct HugePageNewStats {
  int live_blocks = 0;
  size_t mapped_bytes = 0;
  size_t kept_bytes = 0;
  bool active = false;  // operator new is replaced (false in sanitizer builds)
};
HugePageNewStats GetHugePageNewStats();

}  // namespace eocal

#endif  // EOCAL_HUGE_PAGE_NEW_H_
