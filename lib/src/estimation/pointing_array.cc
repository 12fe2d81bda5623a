#include "estimation/pointing_array.h"

#include <algorithm>
#include <cstring>

#include "base/parallel.h"

namespace eocal {
namespace internal {

std::unique_ptr<PointingArray> PointingArray::View(
    const std::vector<Observation>& observations, const std::vector<double>& reference_sigma,
    const std::vector<double>& reference_sigma_vertical, double sigma_rad, double sigma_range,
    bool use_range, double weight_scale, int num_threads) {
  std::unique_ptr<PointingArray> a(new PointingArray());
  const int n = static_cast<int>(observations.size());
  a->size_ = observations.size();
  a->observations_ = &observations;
  a->use_range_ = use_range;
  a->trig_ = std::make_unique<LargeArray<Trig>>(observations.size());
  LargeArray<Trig>& trig = *a->trig_;
  // What MakePointingObservation() derives, computed the same way; whether each chunk's
  // observations all have the whitening of observation 0 (bit for bit).
  CHECK(reference_sigma.empty() || reference_sigma.size() == observations.size());
  CHECK(reference_sigma_vertical.empty() || reference_sigma_vertical.size() == observations.size());
  auto sigma_of = [&](int i) { return reference_sigma.empty() ? 0.0 : reference_sigma[i]; };
  auto vertical_of = [&](int i) {
    return reference_sigma_vertical.empty() ? sigma_of(i) : reference_sigma_vertical[i];
  };
  auto scales_of = [&](int i) {
    return WhiteningOf(observations[i], sigma_rad, sigma_range, weight_scale, sigma_of(i),
                       vertical_of(i));
  };
  const Whitening first = n > 0 ? scales_of(0) : Whitening{0.0, 1.0, 0.0, 0.0};
  const int chunks = NumChunks(n, num_threads);
  std::vector<char> uniform(chunks, 1);
  ParallelForChunks(n, chunks, [&](int chunk, int begin, int end) {
    bool same = true;
    for (int i = begin; i < end; ++i) {
      const PointingObservation p =
          MakePointingObservation(observations[i], sigma_rad, sigma_range, use_range, weight_scale,
                                  sigma_of(i), vertical_of(i));
      trig.Emplace(i, Trig{p.cos_az, p.sin_az, p.cos_el, p.sin_el});
      const Whitening s{p.angle_scale, p.el_ratio, p.range_scale, p.range_from_el};
      same = same && std::memcmp(&s, &first, sizeof(Whitening)) == 0;
    }
    uniform[chunk] = same;
  });
  a->uniform_scales_ = first;
  if (std::find(uniform.begin(), uniform.end(), 0) == uniform.end()) return a;
  // Weights or survey sigmas differ (or some observations are masked): the whitening of each.
  a->scales_ = std::make_unique<LargeArray<Whitening>>(observations.size());
  LargeArray<Whitening>& scales = *a->scales_;
  ParallelFor(n, num_threads, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) scales.Emplace(i, scales_of(i));
  });
  return a;
}

}  // namespace internal
}  // namespace eocal
