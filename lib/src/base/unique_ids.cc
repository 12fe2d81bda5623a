#include "base/unique_ids.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "base/large_array.h"
#include "base/parallel.h"

namespace eocal {
namespace internal {
namespace {

constexpr int kBucketBits = 10;
constexpr int kBuckets = 1 << kBucketBits;  // about 1,000 ids per bucket at 1e6: sorted in cache

// An id's place in its bucket: the low half of its hash (the bucket is chosen by the high bits)
// and its index. 8 bytes: at 1e6 ids the keys are 8 MB of fresh memory, where the hashes and
// 16-byte keys were 24 (a fresh MB costs about a millisecond on these VMs).
struct Key {
  uint32_t hash;
  int index;
};

uint64_t HashOf(std::string_view id) { return std::hash<std::string_view>()(id); }
int BucketOf(uint64_t hash) { return static_cast<int>(hash >> (64 - kBucketBits)); }

bool Before(const RepeatedId& a, const RepeatedId& b) {
  if (b.later < 0) return a.later >= 0;
  return a.later >= 0 && (a.later < b.later || (a.later == b.later && a.earlier < b.earlier));
}

// The first repeat among the keys of one bucket, which are in index order: each key is looked up
// in an open-addressing table of the first occurrences seen so far (equal hashes confirmed by the
// ids), so the first key found there is the bucket's smallest `later`, and the entry it matches
// is its first occurrence. `table` is scratch space, reused between buckets.
RepeatedId FirstRepeatInBucket(const IdList& ids, const Key* begin, const Key* end,
                               std::vector<int>* table) {
  size_t size = 16;
  while (size < 2 * static_cast<size_t>(end - begin)) size *= 2;
  table->assign(size, -1);  // positions of keys in [begin, end), -1 empty
  const size_t mask = size - 1;
  for (const Key* k = begin; k < end; ++k) {
    for (size_t slot = k->hash & mask;; slot = (slot + 1) & mask) {
      int& entry = (*table)[slot];
      if (entry < 0) {
        entry = static_cast<int>(k - begin);
        break;
      }
      const Key& seen = begin[entry];
      if (seen.hash == k->hash && ids[seen.index] == ids[k->index])
        return RepeatedId{seen.index, k->index};
    }
  }
  return RepeatedId();
}

}  // namespace

RepeatedId FindFirstRepeatedId(const IdList& ids, int num_threads) {
  const int n = static_cast<int>(ids.size());
  const int chunks = NumChunks(n, num_threads, 50000);
  // Pass 1: per chunk, how many ids fall in each bucket (the hashes are computed again in pass
  // 2, which is cheaper than storing them).
  std::vector<int> counts(static_cast<size_t>(chunks) * kBuckets, 0);
  ParallelForChunks(n, chunks, [&](int k, int begin, int end) {
    int* count = counts.data() + static_cast<size_t>(k) * kBuckets;
    for (int i = begin; i < end; ++i) {
      const std::string_view id = ids[i];
      if (!id.empty()) ++count[BucketOf(HashOf(id))];
    }
  });
  // Where each chunk's keys of each bucket go: buckets in order, chunks in order within them.
  std::vector<int> next(counts.size()), bucket_start(kBuckets + 1, 0);
  int total = 0;
  for (int b = 0; b < kBuckets; ++b) {
    bucket_start[b] = total;
    for (int k = 0; k < chunks; ++k) {
      next[static_cast<size_t>(k) * kBuckets + b] = total;
      total += counts[static_cast<size_t>(k) * kBuckets + b];
    }
  }
  bucket_start[kBuckets] = total;
  // Pass 2: scatter the keys into their buckets.
  LargeArray<Key> keys(total);
  ParallelForChunks(n, chunks, [&](int k, int begin, int end) {
    int* pos = next.data() + static_cast<size_t>(k) * kBuckets;
    for (int i = begin; i < end; ++i) {
      const std::string_view id = ids[i];
      if (id.empty()) continue;
      const uint64_t h = HashOf(id);
      keys.Emplace(pos[BucketOf(h)]++, Key{static_cast<uint32_t>(h), i});
    }
  });
  // Pass 3: the first repeat of each bucket, by a table of the bucket (in cache).
  const int threads = total >= 100000 ? std::max(1, num_threads) : 1;
  std::vector<RepeatedId> found(threads);
  ParallelForChunks(kBuckets, threads, [&](int t, int first, int last) {
    std::vector<int> table;
    for (int b = first; b < last; ++b) {
      const Key* begin = keys.data() + bucket_start[b];
      const Key* end = keys.data() + bucket_start[b + 1];
      const RepeatedId r = FirstRepeatInBucket(ids, begin, end, &table);
      if (Before(r, found[t])) found[t] = r;
    }
  });
  RepeatedId best;
  for (const RepeatedId& r : found)
    if (Before(r, best)) best = r;
  return best;
}

}  // namespace internal
}  // namespace eocal
