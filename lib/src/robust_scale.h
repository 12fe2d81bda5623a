// Internal: the robust scale of the whitened residuals, for the outlier classification and the
// iteratively reweighted closed form.
#ifndef EOCAL_SRC_ROBUST_SCALE_H_
#define EOCAL_SRC_ROBUST_SCALE_H_

#include <memory>
#include <vector>

#include "solver_state.h"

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
// components of at most 200,000 evenly spaced observations.
double RobustScale(const PointingArray& obs, AzimuthConvention convention, const SolverState& s,
                   int num_threads, std::vector<double>* largest);

// The value of rank v.size() / 2 of non-negative values (what std::nth_element puts there;
// NaN-free), 0 for none.
double MedianOfNonNegative(std::vector<float> v);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_ROBUST_SCALE_H_
