#include "robust_scale.h"

#include <algorithm>
#include <cmath>

#include "large_array.h"
#include "parallel.h"

namespace eocal {
namespace internal {
namespace {

constexpr int kMedianSample = 200000;

double Median(std::vector<float> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

}  // namespace

int CoarseStride(int n) { return std::max(1, n / kCoarseSample); }

std::unique_ptr<PointingArray> GatherEvery(const PointingArray& obs, int stride) {
  const size_t m = (obs.size() + stride - 1) / stride;
  auto out = std::make_unique<PointingArray>(m);
  for (size_t j = 0; j < m; ++j) out->Emplace(j, obs[j * stride]);
  return out;
}

double RobustScale(const PointingArray& obs, AzimuthConvention c, const SolverState& s,
                   int num_threads, std::vector<double>* largest) {
  const int n = static_cast<int>(obs.size());
  // Every element is written below (a reused vector: no fill). A new one is 8 MB at 1e6.
  ReserveLarge(largest, n, num_threads);
  largest->resize(n);
  const double cd = std::cos(s.d[0]), sd = std::sin(s.d[0]);
  // The median's sample: the components of every sample_stride-th observation (evaluated in the
  // same pass), NaN where there is none (masked, or no range).
  const int sample_stride = std::max(1, n / kMedianSample);
  std::vector<float> sample(3 * static_cast<size_t>((n + sample_stride - 1) / sample_stride),
                            std::nanf(""));
  ParallelFor(n, num_threads, [&](int begin, int end) {
    double r[3];
    for (int i = begin; i < end; ++i) {
      const int rows = EvaluateAt(obs[i], c, s, cd, sd, r);
      double big = 0.0;
      for (int j = 0; j < rows; ++j) big = std::max(big, std::abs(r[j]));
      (*largest)[i] = big;
      if (i % sample_stride != 0 || obs[i].angle_scale == 0.0) continue;  // masked: weight 0
      float* slot = sample.data() + 3 * static_cast<size_t>(i / sample_stride);
      for (int j = 0; j < rows; ++j) slot[j] = static_cast<float>(std::abs(r[j]));
    }
  });
  sample.erase(std::remove_if(sample.begin(), sample.end(), [](float v) { return std::isnan(v); }),
               sample.end());
  return 1.4826 * Median(std::move(sample));
}

}  // namespace internal
}  // namespace eocal
