// Internal: the robust scale of the whitened residuals, for the outlier classification and the
// iteratively reweighted closed form.
#ifndef EOCAL_SRC_ROBUST_SCALE_H_
#define EOCAL_SRC_ROBUST_SCALE_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "estimation/solver_state.h"

namespace eocal {
namespace internal {

// Large surveys: the robust initial guess and the robust pre-solves use every CoarseStride()-th
// observation, at most about kCoarseSample of them.
constexpr int kCoarseSample = 20000;
int CoarseStride(int num_observations);

// Every stride-th observation of `obs`, contiguous: the coarse passes then read them from cache,
// not one cache line (or page) apart each.
std::unique_ptr<PointingArray> GatherEvery(const PointingArray& obs, int stride);

// Each observation's largest |whitened residual component| at `s` into *largest (sized to the
// observations), and returns the robust scale 1.4826 x median |component|, the median over the
// components of every MedianSampleStride()-th observation (at most about 200,000 of them).
double RobustScale(const PointingArray& obs, AzimuthConvention convention, const SolverState& s,
                   int num_threads, std::vector<double>* largest);
int MedianSampleStride(int num_observations);

// Which observations the median's sample takes: every stride-th. Divides() is i % stride == 0
// without a division (Lemire's test, exact for every 32-bit i): a pass asks it of each of a
// million observations.
struct SampleStride {
  explicit SampleStride(int s) : stride(s), c(1 + ~uint64_t{0} / static_cast<uint64_t>(s)) {}
  bool Divides(int i) const { return static_cast<uint64_t>(static_cast<uint32_t>(i)) * c <= c - 1; }
  int stride;
  uint64_t c;
};

// What RobustScale() keeps of each observation's residuals: the largest |component| in
// `largest` (one entry per observation, sized by the caller); for every sampled one, its
// |components| in its three slots of `sample` (floats, NaN for a component it does not have and
// for a masked observation). RobustScale() fills one in a pass of its own; the evaluation passes
// of a least-squares solve fill one for the classification that follows (outlier_refit.cc):
// each batched block notes its observations at its full evaluations and remembers the point and
// the epoch, the classification takes a block's observations from here when one of its last two
// full evaluations was at the state classified, and moves the epoch on once it has normalized
// `largest` in place (the record is then no longer raw).
// Two slots, as a block's cache keeps two points (pointing_cost.h): a solve's last, rejected
// candidate does not overwrite what its passes noted at the point the solve ends at. Slot 0 is
// `largest` and sample[0], the ones the classification reads; slot 1 is taken into them by
// TakeFromSlot1().
struct ResidualRecord {
  ResidualRecord(std::vector<double>* largest_per_observation, int num_observations)
      : largest(largest_per_observation),
        every(MedianSampleStride(num_observations)),
        sample_size(3 * static_cast<size_t>((num_observations + every.stride - 1) / every.stride)),
        sample(sample_size, std::nanf("")),
        // Slot 1 uninitialized: only what a pass wrote is ever read.
        largest_1(new double[num_observations]),
        sample_1(new float[sample_size]) {}
  std::vector<double>* largest;
  SampleStride every;
  size_t sample_size;
  std::vector<float> sample;
  std::unique_ptr<double[]> largest_1;
  std::unique_ptr<float[]> sample_1;
  unsigned epoch = 1;
  bool open = true;  // false: the passes no longer note (the problems may outlive the refit)
  // Observation i's `rows` residuals r into slot `slot` (`masked`: weight 0, NaN in the sample).
  void Note(int slot, int i, const double* r, int rows, bool masked) {
    double big = 0.0;
    for (int j = 0; j < rows; ++j) big = std::max(big, std::abs(r[j]));
    (slot == 0 ? largest->data() : largest_1.get())[i] = big;
    if (!every.Divides(i)) return;
    float* cell = (slot == 0 ? sample.data() : sample_1.get()) + SampleIndex(i);
    for (int j = 0; j < 3; ++j)
      cell[j] = !masked && j < rows ? static_cast<float>(std::abs(r[j])) : std::nanf("");
  }
  // Observation i's values of slot 1 into slot 0.
  void TakeFromSlot1(int i) {
    (*largest)[i] = largest_1[i];
    if (!every.Divides(i)) return;
    std::copy_n(sample_1.get() + SampleIndex(i), 3, sample.data() + SampleIndex(i));
  }
  size_t SampleIndex(int i) const { return 3 * static_cast<size_t>(i / every.stride); }
};

// Evaluates at `s` every observation with no (*skip)[i] (skip may be null: all of them) and
// notes it in *record, on up to num_threads threads.
void NoteResidualsAt(const PointingArray& obs, AzimuthConvention convention, const SolverState& s,
                     int num_threads, const std::vector<char>* skip, ResidualRecord* record);

// The median of the sample's values that are not NaN, times 1.4826.
double ScaleOfSample(const std::vector<float>& sample);

// The value of rank v.size() / 2 of non-negative values (what std::nth_element puts there;
// NaN-free), 0 for none.
double MedianOfNonNegative(std::vector<float> v);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_ROBUST_SCALE_H_
