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
  largest->assign(n, 0.0);
  const double cd = std::cos(s.d[0]), sd = std::sin(s.d[0]);
  const int m = (n + stride - 1) / stride;
  ParallelFor(m, num_threads, [&](int begin, int end) {
    double r[3];
    for (int k = begin; k < end; ++k) {
      const int i = k * stride;
      const int rows = EvaluateAt(obs[i], c, s, cd, sd, r);
      double big = 0.0;
      for (int j = 0; j < rows; ++j) big = std::max(big, std::abs(r[j]));
      (*largest)[i] = big;
    }
  });
  const int sample_stride = stride * std::max(1, m / kMedianSample);
  std::vector<float> sample;
  sample.reserve(3 * (n / sample_stride + 1));
  double r[3];
  for (int i = 0; i < n; i += sample_stride) {
    if (obs[i].angle_scale == 0.0) continue;  // masked (weight 0)
    const int rows = EvaluateAt(obs[i], c, s, cd, sd, r);
    for (int k = 0; k < rows; ++k) sample.push_back(static_cast<float>(std::abs(r[k])));
  }
  return 1.4826 * Median(std::move(sample));
}

}  // namespace internal
}  // namespace eocal
