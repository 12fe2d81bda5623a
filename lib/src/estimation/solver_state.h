// Internal: the refinement's solver state (the parameter blocks Ceres works on) and its
// conversion to and from a Calibration. Shared by the refinement, the Fisher information
// (design.cc) and the method comparison (compare.cc), so that all three evaluate the same model,
// axis and range terms included.
#ifndef EOCAL_SRC_SOLVER_STATE_H_
#define EOCAL_SRC_SOLVER_STATE_H_

#include <vector>

#include "eocal/calibration.h"
#include "estimation/pointing_array.h"
#include "model/axis_frame.h"
#include "model/pointing_residual.h"

namespace eocal {
namespace internal {

// Parameter blocks: q (4: w, x, y, z) of local_from_gimbal, t (3, length unit), d (1, rad),
// terms (4: CA, NPAE, TF, TX in rad), range_terms (2: RC in the length unit, RS as a fraction).
struct SolverState {
  double q[4] = {1, 0, 0, 0};
  double t[3] = {0, 0, 0};
  double d[1] = {0};
  double terms[kNumAxisTerms] = {0, 0, 0, 0};
  double range_terms[2] = {0, 0};
  // TPOINT's first-order terms (first_order_terms.h): their ids and values (rad); one more block.
  std::vector<int> first_order_ids;
  std::vector<double> first_order;
  bool with_terms = false;  // evaluate with the axis-term model
  bool has_first_order() const { return !first_order_ids.empty(); }
  // Adds a first-order term (at 0) unless present.
  void AddFirstOrderTerm(int term);

  static SolverState FromCalibration(const Calibration& calibration);
  Calibration ToCalibration(AzimuthConvention convention) const;
};

// A state with what every observation's evaluation at it shares: cos and sin of the pitch offset,
// the frame of the axis terms. Made once for a pass over many observations.
struct EvaluationPoint {
  explicit EvaluationPoint(const SolverState& s);
  const SolverState* state;  // outlives the point
  double cos_d, sin_d;
  AxisFrame<double> frame;
};

// Whitened residuals of one observation at a state (with the axis-term model,
// EvaluateTermsResiduals(), when the state has terms; the same residuals as the batched solve's
// blocks). Returns the number of residuals.
int EvaluateAt(const PointingObservation& o, AzimuthConvention convention,
               const EvaluationPoint& at, double* r);

// The first-order correction (rad) of an observation at the values `first_order` (rad) of the
// terms `ids`.
void FirstOrderCorrectionOf(const PointingObservation& o, const std::vector<int>& ids,
                            const double* first_order, double* d_az, double* d_el);
// Each term's unit correction at the observation, (d_az, d_el) pairs: constant, since the reading
// and the reference are data, so a cost function makes it once.
std::vector<double> FirstOrderBasisOf(const PointingObservation& o, const std::vector<int>& ids);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_SOLVER_STATE_H_
