#include "base/unique_ids.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <unordered_map>

namespace eocal {
namespace internal {
namespace {

// The first repeat by the definition (smallest later, then its first earlier equal), by a map.
RepeatedId Reference(const IdList& ids) {
  std::unordered_map<std::string_view, int> first;
  for (int i = 0; i < static_cast<int>(ids.size()); ++i) {
    if (ids[i].empty()) continue;
    const auto [it, inserted] = first.emplace(ids[i], i);
    if (!inserted) return RepeatedId{it->second, i};
  }
  return RepeatedId();
}

// Lists small and large (one chunk and many, one thread and two), with few and many repeats
// and empty ids, against the reference.
TEST(UniqueIds, FindsTheFirstRepeatLikeAMapDoes) {
  std::mt19937 rng(3);
  for (int n : {0, 1, 2, 50, 5000, 150000}) {
    for (int distinct : {n + 1, n / 2 + 1, 3}) {
      IdList ids;
      for (int i = 0; i < n; ++i) {
        const int v = static_cast<int>(rng() % distinct);
        ids.push_back(v % 97 == 0 ? std::string() : "id" + std::to_string(v));
      }
      const RepeatedId want = Reference(ids);
      for (int threads : {1, 2}) {
        const RepeatedId got = FindFirstRepeatedId(ids, threads);
        EXPECT_EQ(got.later, want.later) << n << " " << distinct << " " << threads;
        EXPECT_EQ(got.earlier, want.earlier) << n << " " << distinct << " " << threads;
      }
    }
  }
}

// One repeat, far from its first occurrence, among 200,000 distinct ids; none when renamed.
TEST(UniqueIds, OneRepeatAmongManyDistinct) {
  IdList ids;
  for (int i = 0; i < 200000; ++i) ids.push_back(i == 180000 ? "n17" : "n" + std::to_string(i));
  const RepeatedId r = FindFirstRepeatedId(ids, 2);
  EXPECT_EQ(r.earlier, 17);
  EXPECT_EQ(r.later, 180000);
  ids.Set(180000, "n180000");
  EXPECT_LT(FindFirstRepeatedId(ids, 2).later, 0);
}

}  // namespace
}  // namespace internal
}  // namespace eocal
