#include "pointing_array.h"

#include "parallel.h"

namespace eocal {
namespace internal {

std::unique_ptr<PointingArray> PointingArray::View(const std::vector<Observation>& observations,
                                                   double sigma_rad, double sigma_range,
                                                   bool use_range, double weight_scale,
                                                   int num_threads) {
  std::unique_ptr<PointingArray> a(new PointingArray());
  a->size_ = observations.size();
  a->observations_ = &observations;
  a->use_range_ = use_range;
  a->derived_ = std::make_unique<LargeArray<Derived>>(observations.size());
  LargeArray<Derived>& derived = *a->derived_;
  ParallelFor(static_cast<int>(observations.size()), num_threads, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      // What MakePointingObservation() derives, computed the same way.
      const PointingObservation p =
          MakePointingObservation(observations[i], sigma_rad, sigma_range, use_range, weight_scale);
      derived.Emplace(
          i, Derived{p.cos_az, p.sin_az, p.cos_el, p.sin_el, p.angle_scale, p.range_scale});
    }
  });
  return a;
}

}  // namespace internal
}  // namespace eocal
