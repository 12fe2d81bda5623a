// Internal: corresponding points added to a ClosedFormAccumulator in batches of columns, so that
// the sums run in AddColumns()' register loop instead of one call per point, and accumulated on
// several threads.
#ifndef EOCAL_SRC_POINT_BATCH_H_
#define EOCAL_SRC_POINT_BATCH_H_

#include <Eigen/Core>
#include <vector>

#include "base/parallel.h"
#include "eocal/closed_form.h"

namespace eocal {
namespace internal {

class PointBatch {
 public:
  explicit PointBatch(ClosedFormAccumulator* accumulator) : accumulator_(accumulator) {}
  ~PointBatch() { Flush(); }
  PointBatch(const PointBatch&) = delete;
  PointBatch& operator=(const PointBatch&) = delete;

  void Add(const Eigen::Vector3d& p_in_gimbal, const Eigen::Vector3d& p_in_local, double w) {
    in_gimbal_.col(count_) = p_in_gimbal;
    in_local_.col(count_) = p_in_local;
    weights_[count_] = w;
    if (++count_ == kColumns) Flush();
  }
  // Adds the buffered points to the accumulator (before reading it).
  void Flush() {
    if (count_ == 0) return;
    accumulator_->AddColumns(in_gimbal_.leftCols(count_), in_local_.leftCols(count_),
                             weights_.head(count_));
    count_ = 0;
  }

 private:
  static constexpr int kColumns = 256;
  ClosedFormAccumulator* accumulator_;
  Eigen::Matrix<double, 3, kColumns> in_gimbal_, in_local_;
  Eigen::Matrix<double, kColumns, 1> weights_;
  int count_ = 0;
};

// The points that add_range(begin, end, &batch) adds for the indices [begin, end), accumulated
// on up to num_threads chunks of [0, n) (at least 50,000 indices each) and merged in order.
template <typename AddRange>
ClosedFormAccumulator AccumulateInParallel(int n, int num_threads, AddRange add_range) {
  const int chunks = NumChunks(n, num_threads, 50000);
  std::vector<ClosedFormAccumulator> parts(chunks);
  ParallelForChunks(n, chunks, [&](int k, int begin, int end) {
    PointBatch batch(&parts[k]);
    add_range(begin, end, &batch);
  });
  for (int k = 1; k < chunks; ++k) parts[0].Merge(parts[k]);
  return parts[0];
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_POINT_BATCH_H_
