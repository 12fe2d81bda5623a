#include "robust_scale.h"

#include <algorithm>
#include <cmath>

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

double RobustScale(const PointingArray& obs, AzimuthConvention c, const SolverState& s,
                   int num_threads, std::vector<double>* largest, int stride) {
  const int n = static_cast<int>(obs.size());
  largest->resize(n);  // the evaluated elements are written below (a reused vector: no fill)
  const double cd = std::cos(s.d[0]), sd = std::sin(s.d[0]);
  const int m = (n + stride - 1) / stride;
  // The median's sample: the components of every sample_stride-th observation (a multiple of
  // stride, so evaluated in the same pass), NaN where there is none (masked, or no range).
  const int sample_stride = stride * std::max(1, m / kMedianSample);
  std::vector<float> sample(3 * static_cast<size_t>((n + sample_stride - 1) / sample_stride),
                            std::nanf(""));
  ParallelFor(m, num_threads, [&](int begin, int end) {
    double r[3];
    for (int k = begin; k < end; ++k) {
      const int i = k * stride;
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
