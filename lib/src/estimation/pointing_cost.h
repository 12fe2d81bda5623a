// Internal: the refinement's Ceres cost functions. pointing_cost.cc is the one translation unit
// that instantiates Ceres' automatic differentiation (slow to compile: keep it alone).
//
//   per observation (autodiff): parameter blocks q (4), t (3), d (1), and with terms also the axis
//     terms (4) and the range terms (2); 2 or 3 residuals (pointing_residual.h).
//   batched (analytic): many observations in one block with parameter blocks q, t, d, returning 9
//     residuals r_b = [z; e] with Jacobian J_b = [S; 0], where S^T S = N = sum_i w_i J_i^T J_i
//     (8 x 8, ambient q, t, d), S^T z = g = sum_i w_i J_i^T r_i, and e^2 = sum_i rho(|r_i|^2) -
//     |z|^2. So 0.5 |r_b|^2 is the block's exact (robust) cost, J_b^T r_b its exact gradient and
//     J_b^T J_b its exact Gauss-Newton matrix (IRLS weights w_i = rho'(|r_i|^2)). With terms the
//     same over 14 ambient parameters (q, t, d, CA, NPAE, TF, TX, RC, RS): 15 residuals.
#ifndef EOCAL_SRC_POINTING_COST_H_
#define EOCAL_SRC_POINTING_COST_H_

#include <ceres/ceres.h>

#include <memory>
#include <vector>

#include "eocal/axis_terms.h"
#include "eocal/types.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "model/axis_frame.h"

namespace eocal {
namespace internal {

// One observation, blocks q, t, d.
ceres::CostFunction* MakePointingCost(const PointingObservation& o, AzimuthConvention convention);
// One observation with the axis-term model, blocks q, t, d, terms, range_terms (north_cw).
ceres::CostFunction* MakePointingTermsCost(const PointingObservation& o);

// The point of an evaluation with terms (the blocks q, t, d, terms, range terms) and what every
// observation's evaluation there shares: the frame of the axis terms and its derivatives.
struct TermsPoint {
  explicit TermsPoint(double const* const* blocks);
  const double *q, *t, *d, *terms, *range_terms;
  AxisFrame<double> frame;
  AxisFrameDerivatives frame_derivatives;
};

// One observation's whitened residuals with terms (EvaluateTermsResiduals()) and, when `jacobian`
// is not null, their rows of 14 ambient derivatives (row-major: q 4, t 3, d, CA, NPAE, TF, TX, RC,
// RS), analytic. Returns the number of rows.
// `d_azimuth` (may be null) receives the rows' derivatives over the azimuth reading (per rad).
int EvaluateTermsRows(const TermsPoint& at, const PointingObservation& o, double* r,
                      double* jacobian, double* d_azimuth = nullptr);

// With N first-order terms at `first_order` (rad; first_order_terms.h) whose unit corrections at
// the observation are `basis` (FirstOrderBasisOf()): the observation's residuals and, when
// `jacobian` is not null, rows of 14 + N (the 14 of EvaluateTermsRows(), then the N terms),
// analytic: a term moves the azimuth reading and the elevation (through the pitch offset's
// column) by its unit correction.
int EvaluateFirstOrderRows(const TermsPoint& at, const double* first_order,
                           const std::vector<double>& basis, const PointingObservation& o,
                           double* r, double* jacobian);
// One observation with first-order terms: blocks q, t, d, terms, range_terms, first_order (N).
ceres::CostFunction* MakeFirstOrderTermsCost(const PointingObservation& o,
                                             const std::vector<int>& ids);

// A batched block's last full evaluation. The solver's last Jacobian evaluation is at the final
// point, where the covariance and the identifiability analysis evaluate again, and the next
// problem of a refinement (the refit's next round) starts there: ProblemBuilder hands the same
// cache to the block of the next problem that has the same observations and loss.
// Two points are kept: a solve's rejected last candidate does not evict the accepted point the
// solve ends at.
struct BatchedCache {
  static constexpr int kMaxParameters = 14;
  struct Entry {
    bool valid = false;
    double key[kMaxParameters] = {};
    double residuals[kMaxParameters + 1] = {};
    std::vector<double> jacobians[5];
    // Whether the evaluation at `key` noted its observations in the ResidualRecord's slot of the
    // entry's index, under recorded_epoch (false: none attached, or it failed).
    bool recorded = false;
    unsigned recorded_epoch = 0;
  };
  Entry entries[2];
  int newest = 0;
};

// The model of a batched block: without terms the blocks q, t, d (8 ambient parameters); with
// terms also the axis terms (4) and the range terms (2) (14, north_cw). With kTermsRangeHeld the
// range terms are constant in the problem: their rows of the normal matrix are left zero (the
// solver never reads their Jacobian), a sixth less work per observation.
enum class BatchedModel { kPlain, kTerms, kTermsRangeHeld };

// Many observations in one block (see above), of the model `model` (P = 8 or 14 ambient
// parameters, analytic Jacobians), P + 1 residuals. `obs` must outlive the cost; `loss` may be
// null.
class BatchedPointingCost : public ceres::CostFunction {
 public:
  // `cache`: shared with earlier blocks of the same observations and loss (a new one when null).
  // `indices`: the block's observations (shared with the builder's record of the block).
  // `record` (may be null; outliving the cost): where full evaluations note their observations'
  // residuals for the next classification (robust_scale.h).
  BatchedPointingCost(const PointingArray* obs, std::shared_ptr<const std::vector<int>> indices,
                      AzimuthConvention convention, const ceres::LossFunction* loss,
                      std::shared_ptr<BatchedCache> cache = nullptr,
                      BatchedModel model = BatchedModel::kPlain,
                      std::shared_ptr<ResidualRecord> record = nullptr);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  // The block's observations.
  const std::vector<int>& indices() const { return *indices_; }
  // The slot of the record that holds this block's observations at exactly `state`, noted under
  // the record's current epoch; -1 when none does.
  int RecordedSlotAt(const SolverState& state) const;

 private:
  // Relative distance (to max(1, |x|_inf)) from the cached point within which the cached
  // linearization serves an evaluation (the second Gauss-Newton step of a solve from a good
  // start is about 1e-12 of the parameters without terms; with terms, whose combinations with
  // the rotation and the pitch offset are weakly determined, about 1e-9).
  static constexpr double kLinearizationStep = 1e-9;
  // Serves an evaluation at `key` (the P parameters) from the cache when it applies.
  bool ServeFromCache(const double* key, double* residuals, double** jacobians) const;
  void Store(const double* key, const double* residuals, const double* root,
             double** jacobians) const;
  int num_parameters() const { return with_terms_ ? 14 : 8; }  // P
  int num_blocks() const { return with_terms_ ? 5 : 3; }

  bool with_terms_;
  bool range_terms_held_;

  // Each block is evaluated by one thread at a time, and one problem at a time.
  std::shared_ptr<BatchedCache> cache_;
  const PointingArray* obs_;
  std::shared_ptr<const std::vector<int>> indices_;
  AzimuthConvention convention_;
  const ceres::LossFunction* loss_;
  std::shared_ptr<ResidualRecord> record_;  // noted only while open
};

// The robust loss of `type` at `scale` (in units of the whitened residual); null for kNone.
std::unique_ptr<ceres::LossFunction> MakeLoss(LossType type, double scale);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_POINTING_COST_H_
