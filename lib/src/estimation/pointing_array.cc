#include "estimation/pointing_array.h"

#include <algorithm>
#include <cstring>

#include "base/parallel.h"

namespace eocal {
namespace internal {

std::unique_ptr<PointingArray> PointingArray::View(const std::vector<Observation>& observations,
                                                   const std::vector<double>& reference_sigma,
                                                   double sigma_rad, double sigma_range,
                                                   bool use_range, double weight_scale,
                                                   int num_threads) {
  std::unique_ptr<PointingArray> a(new PointingArray());
  const int n = static_cast<int>(observations.size());
  a->size_ = observations.size();
  a->observations_ = &observations;
  a->use_range_ = use_range;
  a->trig_ = std::make_unique<LargeArray<Trig>>(observations.size());
  LargeArray<Trig>& trig = *a->trig_;
  // What MakePointingObservation() derives, computed the same way; whether each chunk's
  // observations all have the scales of observation 0 (bit for bit).
  CHECK(reference_sigma.empty() || reference_sigma.size() == observations.size());
  auto sigma_of = [&](int i) { return reference_sigma.empty() ? 0.0 : reference_sigma[i]; };
  auto scales_of = [&](int i) {
    Scales s;
    WhiteningScales(observations[i], sigma_rad, sigma_range, weight_scale, sigma_of(i),
                    &s.angle_scale, &s.range_scale);
    return s;
  };
  const Scales first = n > 0 ? scales_of(0) : Scales{0.0, 0.0};
  const int chunks = NumChunks(n, num_threads);
  std::vector<char> uniform(chunks, 1);
  ParallelForChunks(n, chunks, [&](int chunk, int begin, int end) {
    bool same = true;
    for (int i = begin; i < end; ++i) {
      const PointingObservation p = MakePointingObservation(observations[i], sigma_rad, sigma_range,
                                                            use_range, weight_scale, sigma_of(i));
      trig.Emplace(i, Trig{p.cos_az, p.sin_az, p.cos_el, p.sin_el});
      const Scales s{p.angle_scale, p.range_scale};
      same = same && std::memcmp(&s, &first, sizeof(Scales)) == 0;
    }
    uniform[chunk] = same;
  });
  a->uniform_scales_ = first;
  if (std::find(uniform.begin(), uniform.end(), 0) == uniform.end()) return a;
  // Weights differ (or some observations are masked): the scales of each.
  a->scales_ = std::make_unique<LargeArray<Scales>>(observations.size());
  LargeArray<Scales>& scales = *a->scales_;
  ParallelFor(n, num_threads, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) scales.Emplace(i, scales_of(i));
  });
  return a;
}

}  // namespace internal
}  // namespace eocal
