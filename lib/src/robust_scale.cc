#include "robust_scale.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>

#include "large_array.h"
#include "parallel.h"

namespace eocal {
namespace internal {
namespace {

constexpr int kMedianSample = 200000;

// The bit pattern without the sign (-0 is 0).
uint32_t Bits(float x) {
  uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b & 0x7fffffffu;
}

}  // namespace

// Non-negative floats' bit patterns order as the values: a histogram of the patterns' high 16
// bits finds the median's bin, and nth_element orders only that bin's values (a few thousand of
// the 600,000 components of a million-observation survey: 7 -> about 1 ms).
double MedianOfNonNegative(std::vector<float> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  if (v.size() < (size_t{1} << 15)) {  // small: the histogram's 65,536 bins would cost more
    std::nth_element(v.begin(), v.begin() + mid, v.end());
    return v[mid];
  }
  std::vector<uint32_t> count(size_t{1} << 16, 0);
  for (float x : v) ++count[Bits(x) >> 16];
  size_t below = 0;
  uint32_t bin = 0;
  while (below + count[bin] <= mid) below += count[bin++];
  std::vector<float> in_bin;
  in_bin.reserve(count[bin]);
  for (float x : v)
    if (Bits(x) >> 16 == bin) in_bin.push_back(x);
  std::nth_element(in_bin.begin(), in_bin.begin() + (mid - below), in_bin.end());
  return in_bin[mid - below];
}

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
  return 1.4826 * MedianOfNonNegative(std::move(sample));
}

}  // namespace internal
}  // namespace eocal
