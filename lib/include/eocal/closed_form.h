// The paper's closed form (eqs. 2-5): the weighted least-squares rotation and translation
//
//   F = argmin_{R,T} sum_i w_i || R (p_i + T) - P_i ||^2            (eq. 2)
//
// solved by the weighted centroids (eq. 3: T = R^T Pbar - pbar) and the SVD of the weighted
// cross-covariance of the centred points (eqs. 4-5: S = Psi W Z^T = U D V^T, R = V U^T), with the
// reflection guard the paper lacks: R = V diag(1, 1, det(V U^T)) U^T.
#ifndef EOCAL_CLOSED_FORM_H_
#define EOCAL_CLOSED_FORM_H_

#include <Eigen/Core>
#include <string>

#include "eocal/calibration.h"
#include "eocal/observations.h"

namespace eocal {

struct ClosedFormOptions {
  // A point set whose second-largest principal spread (square root of the eigenvalue of the
  // weighted scatter) is below about this fraction of the largest (to within a factor of 3) is
  // rejected as collinear; one whose spread is below this fraction of its distance from the
  // origin, as coincident. Rounding makes spreads below ~1e-8 meaningless.
  double degeneracy_tolerance = 1e-7;
  // Keep the paper's plain R = V U^T even when it is a reflection (det = -1). Only for studying
  // the paper; a reflection is never a valid calibration.
  bool allow_reflection = false;
  // EstimateClosedForm() accumulates the observations on up to this many threads (>= 1); the
  // result differs between thread counts only by rounding.
  int num_threads = 1;

  bool IsValid(std::string* error) const;
};

struct ClosedFormSummary {
  int num_points = 0;
  // Singular values of S, descending.
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();
  // True when V U^T was a reflection and the guard flipped the last singular vector.
  bool reflection_corrected = false;
  // False when the translation could not be estimated (every reference is a direction): then
  // only R is fitted (the rotation-only Wahba problem) and T is 0.
  bool translation_estimated = true;
  std::string message;
};

// Eqs. 3-5 accumulated in one streaming pass (sums of the points shifted by the first one, for
// accuracy far from the origin), for callers that do not want to build point matrices.
class ClosedFormAccumulator {
 public:
  // Adds a corresponding pair with weight w > 0 (not checked here: validate before).
  void Add(const Eigen::Vector3d& p_in_gimbal, const Eigen::Vector3d& p_in_local, double w);
  // Adds corresponding columns (vectorised).
  void AddColumns(const Eigen::Ref<const Eigen::Matrix3Xd>& in_gimbal,
                  const Eigen::Ref<const Eigen::Matrix3Xd>& in_local,
                  const Eigen::Ref<const Eigen::VectorXd>& weights);
  // Adds every point of `other` (accumulated independently, e.g. on another thread).
  void Merge(const ClosedFormAccumulator& other);
  int num_points() const { return n_; }
  // R and T minimising eq. 2 over the added points; throws eocal::Error like AlignPointSets().
  void Solve(const ClosedFormOptions& options, Eigen::Matrix3d* local_from_gimbal,
             Eigen::Vector3d* translation_in_gimbal, ClosedFormSummary* summary) const;

 private:
  int n_ = 0;
  Eigen::Vector3d shift_p_ = Eigen::Vector3d::Zero(), shift_q_ = Eigen::Vector3d::Zero();
  double wsum_ = 0.0;
  Eigen::Vector3d sum_p_ = Eigen::Vector3d::Zero(), sum_q_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_pq_ = Eigen::Matrix3d::Zero(), sum_pp_ = Eigen::Matrix3d::Zero(),
                  sum_qq_ = Eigen::Matrix3d::Zero();
};

// Eqs. 2-5 on point sets. Columns of `points_in_gimbal` (p_i) and `points_in_local` (P_i) are
// corresponding points; `weights` (w_i > 0) has one entry per column. Throws eocal::Error for
// fewer than 3 points, mismatched sizes, non-finite values, non-positive weights, and collinear or
// coincident point sets (which do not determine the rotation).
void AlignPointSets(const ClosedFormOptions& options, const Eigen::Matrix3Xd& points_in_gimbal,
                    const Eigen::Matrix3Xd& points_in_local, const Eigen::VectorXd& weights,
                    Eigen::Matrix3d* local_from_gimbal, Eigen::Vector3d* translation_in_gimbal,
                    ClosedFormSummary* summary);

// Rotation only: argmin_R sum_i w_i || R p_i - P_i ||^2 (no centring), for unit directions.
void AlignDirections(const ClosedFormOptions& options, const Eigen::Matrix3Xd& directions_in_gimbal,
                     const Eigen::Matrix3Xd& directions_in_local, const Eigen::VectorXd& weights,
                     Eigen::Matrix3d* local_from_gimbal, ClosedFormSummary* summary);

// Corresponding point sets ready for the closed form: positions (eqs. 2-5) or, when fewer than 3
// references are positions, unit directions (rotation only).
struct ClosedFormPoints {
  Eigen::Matrix3Xd in_gimbal;  // p_i
  Eigen::Matrix3Xd in_local;   // P_i
  Eigen::VectorXd weights;     // w_i > 0
  bool positions = true;       // false: directions, rotation only
  int num_left_out = 0;        // direction-only references left out of a position fit
};

// Builds the point sets of EstimateClosedForm() (see there) for pitch offset `pitch_offset_deg`.
ClosedFormPoints MakeClosedFormPoints(const ObservationSet& set, double pitch_offset_deg);

// Solves the closed form on prepared points; writes R and T (T = 0 for directions).
void SolveClosedForm(const ClosedFormOptions& options, const ClosedFormPoints& points,
                     Eigen::Matrix3d* local_from_gimbal, Eigen::Vector3d* translation_in_gimbal,
                     ClosedFormSummary* summary);

// The closed form on observations with a given pitch offset (degrees, added to the gimbal
// elevations): p_i = rho_i u(a_i, e_i + d), P_i the reference position. rho_i is the laser range
// when measured, else the reference range |P_i| as a proxy. When every reference is a direction,
// the rotation-only problem is solved and T = 0; when only some are, those are left out of the
// translation fit (if at least 3 positions remain) or all are treated as directions.
// Writes R and T into *calibration, sets its pitch offset and convention.
void EstimateClosedForm(const ClosedFormOptions& options, const ObservationSet& set,
                        double pitch_offset_deg, Calibration* calibration,
                        ClosedFormSummary* summary);

}  // namespace eocal

#endif  // EOCAL_CLOSED_FORM_H_
