// The large-block allocation policy (eocal/huge_page_new.h), linked into this test binary as into
// the eocal command: every test here runs on it.
#include "base/huge_page_new.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "base/large_array.h"

namespace eocal {
namespace {

constexpr uintptr_t kHuge = uintptr_t{1} << 21;

bool HugeAligned(const void* p) { return (reinterpret_cast<uintptr_t>(p) & (kHuge - 1)) == 0; }

TEST(HugePageNew, LargeBlocksGetTheirOwnAlignedMappingAndAreReleased) {
  if (!GetHugePageNewStats().active) GTEST_SKIP() << "not replaced in sanitizer builds";
  const HugePageNewStats before = GetHugePageNewStats();
  {
    std::vector<double> v(3 << 17);  // 3 MiB
    EXPECT_TRUE(HugeAligned(v.data()));
    v.back() = 1.0;
    const HugePageNewStats during = GetHugePageNewStats();
    EXPECT_EQ(during.live_blocks, before.live_blocks + 1);
    // Whole huge pages: 4 MiB for 3 (or a kept block of at most twice that).
    const size_t mapped = during.mapped_bytes - before.mapped_bytes;
    EXPECT_EQ(mapped % (size_t{2} << 20), 0u);
    EXPECT_GE(mapped, size_t{4} << 20);
    EXPECT_LE(mapped, size_t{8} << 20);
    std::vector<char> exact(kHugePageNewThreshold);
    EXPECT_TRUE(HugeAligned(exact.data()));
    EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks + 2);
  }
  EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks);
  EXPECT_EQ(GetHugePageNewStats().mapped_bytes, before.mapped_bytes);
}

TEST(HugePageNew, ReleasedBlocksAreKeptReusedAndDroppedForANewMapping) {
  if (!GetHugePageNewStats().active) GTEST_SKIP() << "not replaced in sanitizer builds";
  const size_t bytes = size_t{13} << 20;  // 14 MiB mapped
  const HugePageNewStats before = GetHugePageNewStats();
  auto first = std::make_unique<char[]>(bytes);
  first[bytes - 1] = 'x';
  const void* address = first.get();
  first.reset();
  const HugePageNewStats after = GetHugePageNewStats();
  EXPECT_EQ(after.live_blocks, before.live_blocks);
  EXPECT_GE(after.kept_bytes, size_t{14} << 20);
  // The next block of about that size is the kept one, not a new mapping.
  auto second = std::make_unique<char[]>(bytes - 100);
  EXPECT_EQ(second.get(), address);
  EXPECT_EQ(GetHugePageNewStats().kept_bytes, after.kept_bytes - (size_t{14} << 20));
  // One that no kept block fits is a new mapping, and the kept ones are unmapped before it (they
  // never add to the peak).
  second.reset();
  EXPECT_GE(GetHugePageNewStats().kept_bytes, size_t{14} << 20);
  auto big = std::make_unique<char[]>(size_t{40} << 20);
  EXPECT_EQ(GetHugePageNewStats().kept_bytes, 0u);
}

TEST(HugePageNew, SmallBlocksStayWithMalloc) {
  if (!GetHugePageNewStats().active) GTEST_SKIP() << "not replaced in sanitizer builds";
  const int before = GetHugePageNewStats().live_blocks;
  std::vector<std::unique_ptr<char[]>> blocks;
  for (int i = 0; i < 1000; ++i) blocks.emplace_back(new char[kHugePageNewThreshold - 1 - i]);
  EXPECT_EQ(GetHugePageNewStats().live_blocks, before);
  auto one = std::make_unique<std::string>(100, 'x');
  EXPECT_EQ(GetHugePageNewStats().live_blocks, before);
}

TEST(HugePageNew, ManyThreadsAllocateAndFreeLargeBlocks) {
  if (!GetHugePageNewStats().active) GTEST_SKIP() << "not replaced in sanitizer builds";
  const HugePageNewStats before = GetHugePageNewStats();
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([t] {
      for (int i = 0; i < 50; ++i) {
        std::vector<int> v((size_t{1} << 18) * (1 + (i + t) % 3), t);
        if (!HugeAligned(v.data()) || v[v.size() / 2] != t) std::abort();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks);
  EXPECT_EQ(GetHugePageNewStats().mapped_bytes, before.mapped_bytes);
}

TEST(HugePageNew, ImpossibleRequestsFailAsTheStandardSays) {
  // (The sanitizers' operator new aborts on such sizes by default.)
  if (!GetHugePageNewStats().active) GTEST_SKIP() << "not replaced in sanitizer builds";
  // More than any address space: the mapping and malloc both refuse.
  const size_t huge = size_t{1} << 62;
  EXPECT_EQ(new (std::nothrow) char[huge], nullptr);
  EXPECT_THROW((void)std::make_unique<char[]>(huge), std::bad_alloc);
}

TEST(HugePageNew, LargeArrayIsOnWholeAlignedHugePages) {
  internal::LargeArray<double> a(300000);  // 2.3 MiB
  EXPECT_TRUE(HugeAligned(a.begin()));
  a.Emplace(299999, 2.0);
  EXPECT_EQ(a[299999], 2.0);
}

// With the policy linked, a LargeArray's memory is one of its blocks: a released array's is kept
// and is the next one's (no fresh pages), where an array mapping its own would unmap it.
TEST(HugePageNew, LargeArraysTakeTheirMemoryFromThePolicyAndReuseIt) {
  if (!GetHugePageNewStats().active) GTEST_SKIP() << "not replaced in sanitizer builds";
  EXPECT_TRUE(internal::operator_new_maps_huge_pages.load());
  const HugePageNewStats before = GetHugePageNewStats();
  const void* first = nullptr;
  {
    internal::LargeArray<double> a(400000);  // 3.1 MiB: two huge pages
    first = a.begin();
    EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks + 1);
  }
  EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks);
  internal::LargeArray<double> b(350000);  // fits the kept block (within twice its size)
  EXPECT_EQ(static_cast<const void*>(b.begin()), first);
}

}  // namespace
}  // namespace eocal
