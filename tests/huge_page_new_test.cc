// The large-block allocation policy (eocal/huge_page_new.h), linked into this test binary as into
// the eocal command: every test here runs on it.
#include "eocal/huge_page_new.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "large_array.h"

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
    // Whole huge pages: 4 MiB for 3.
    EXPECT_EQ(during.mapped_bytes - before.mapped_bytes, size_t{4} << 20);
    std::vector<char> exact(kHugePageNewThreshold);
    EXPECT_TRUE(HugeAligned(exact.data()));
    EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks + 2);
  }
  EXPECT_EQ(GetHugePageNewStats().live_blocks, before.live_blocks);
  EXPECT_EQ(GetHugePageNewStats().mapped_bytes, before.mapped_bytes);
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

}  // namespace
}  // namespace eocal
