#include "estimation/robust_scale.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>

#include "base/large_array.h"
#include "base/parallel.h"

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

int MedianSampleStride(int num_observations) {
  return std::max(1, num_observations / kMedianSample);
}

double ScaleOfSample(const std::vector<float>& sample) {
  std::vector<float> values;
  values.reserve(sample.size());
  for (float v : sample)
    if (!std::isnan(v)) values.push_back(v);
  return 1.4826 * MedianOfNonNegative(std::move(values));
}

void NoteResidualsAt(const PointingArray& obs, AzimuthConvention c, const SolverState& s,
                     int num_threads, const std::vector<char>* skip, ResidualRecord* record) {
  const EvaluationPoint at(s);
  ParallelFor(static_cast<int>(obs.size()), num_threads, [&](int begin, int end) {
    double r[3];
    for (int i = begin; i < end; ++i) {
      if (skip != nullptr && (*skip)[i]) continue;
      const PointingObservation o = obs[i];
      record->Note(0, i, r, EvaluateAt(o, c, at, r), o.angle_scale == 0.0);
    }
  });
}

double RobustScale(const PointingArray& obs, AzimuthConvention c, const SolverState& s,
                   int num_threads, std::vector<double>* largest) {
  const int n = static_cast<int>(obs.size());
  // Every element is written below (a reused vector: no fill). A new one is 8 MB at 1e6.
  ReserveLarge(largest, n, num_threads);
  largest->resize(n);
  // The median's sample: the components of every sampled observation, evaluated in the same
  // pass.
  ResidualRecord record(largest, n);
  NoteResidualsAt(obs, c, s, num_threads, nullptr, &record);
  return ScaleOfSample(record.sample);
}

}  // namespace internal
}  // namespace eocal
