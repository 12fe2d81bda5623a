// Internal: the first repeated id of a list, found without copying or sorting the ids:
// their 64-bit hashes are partitioned by the top bits and each partition searched for repeats
// with a small hash table of its own, in parallel (the CSV reader's duplicate check).
#ifndef EOCAL_SRC_UNIQUE_IDS_H_
#define EOCAL_SRC_UNIQUE_IDS_H_

#include "eocal/id_list.h"

namespace eocal {
namespace internal {

// Indexes into the ids; later < 0 when every non-empty id is unique. The first repeat is
// the one with the smallest `later`, and of its earlier equals the first.
struct RepeatedId {
  int earlier = -1;
  int later = -1;
};

// Empty ids are not compared. Uses up to num_threads threads.
RepeatedId FindFirstRepeatedId(const IdList& ids, int num_threads);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_UNIQUE_IDS_H_
