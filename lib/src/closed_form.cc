#include "eocal/closed_form.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

namespace eocal {

bool ClosedFormOptions::IsValid(std::string* error) const {
  if (!(degeneracy_tolerance > 0.0 && degeneracy_tolerance < 1.0)) {
    *error = "degeneracy_tolerance must be in (0, 1)";
    return false;
  }
  return true;
}

namespace {

void CheckInputs(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, const Eigen::VectorXd& w,
                 const char* what) {
  if (a.cols() != b.cols() || a.cols() != w.size()) {
    throw Error(std::string(what) + ": point sets and weights have different sizes (" +
                std::to_string(a.cols()) + ", " + std::to_string(b.cols()) + ", " +
                std::to_string(w.size()) + ")");
  }
  if (a.cols() < 3) {
    throw Error(std::string(what) + ": " + std::to_string(a.cols()) +
                    " usable point(s); at least 3 non-collinear points are needed",
                "observe at least 3 well-separated reference targets");
  }
  if (!a.allFinite() || !b.allFinite()) {
    throw Error(std::string(what) + ": a point coordinate is not finite (NaN or infinity)");
  }
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    if (!(std::isfinite(w[i]) && w[i] > 0.0)) {
      throw Error(std::string(what) + ": weight of point " + std::to_string(i + 1) +
                      " is not a positive finite number",
                  "weights must be > 0");
    }
  }
}

// Checks that a weighted scatter (centred or not) spans at least a plane.
void CheckSpread(const Eigen::Matrix3d& scatter, double scale2, double tolerance,
                 const char* set_name, bool centred) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(0.0);  // ascending
  const double tol2 = tolerance * tolerance;
  if (centred && ev[2] <= tol2 * scale2) {
    throw Error(std::string("the ") + set_name + " points are coincident: they do not determine a rotation",
                "use at least 3 distinct, well-separated reference targets");
  }
  if (ev[1] <= tol2 * ev[2]) {
    throw Error(std::string("the ") + set_name + (centred ? " points are collinear" : " directions are all parallel") +
                    ": the rotation about their common line is not determined",
                "add reference targets off the line through the others");
  }
}

void RotationFromCrossCovariance(const ClosedFormOptions& options, const Eigen::Matrix3d& s,
                                 Eigen::Matrix3d* r, ClosedFormSummary* summary) {
  // Eq. 5: svd(S) = U D V^T, R = V U^T; guard: R = V diag(1, 1, det(V U^T)) U^T.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  const bool reflection = (v * u.transpose()).determinant() < 0.0;
  if (reflection && !options.allow_reflection) d(2, 2) = -1.0;
  *r = v * d * u.transpose();
  summary->singular_values = svd.singularValues();
  summary->reflection_corrected = reflection && !options.allow_reflection;
}

}  // namespace

void AlignPointSets(const ClosedFormOptions& options, const Eigen::Matrix3Xd& p,
                    const Eigen::Matrix3Xd& big_p, const Eigen::VectorXd& w,
                    Eigen::Matrix3d* local_from_gimbal, Eigen::Vector3d* translation_in_gimbal,
                    ClosedFormSummary* summary) {
  CheckInputs(p, big_p, w, "closed form");
  ClosedFormSummary local_summary;
  ClosedFormSummary* s = summary ? summary : &local_summary;
  *s = ClosedFormSummary();
  s->num_points = static_cast<int>(p.cols());

  // Eq. 3: weighted centroids.
  const double wsum = w.sum();
  const Eigen::Vector3d pbar = (p * w) / wsum;
  const Eigen::Vector3d big_pbar = (big_p * w) / wsum;
  // Eq. 4: S = sum_i w_i (p_i - pbar)(P_i - Pbar)^T, and the two scatters for the checks.
  // One pass over the points accumulating second moments, then centred by the centroids.
  Eigen::Matrix3d s_raw = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d cp_raw = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d cq_raw = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    const Eigen::Vector3d a = p.col(i) - pbar;
    const Eigen::Vector3d b = big_p.col(i) - big_pbar;
    s_raw.noalias() += (w[i] * a) * b.transpose();
    cp_raw.noalias() += (w[i] * a) * a.transpose();
    cq_raw.noalias() += (w[i] * b) * b.transpose();
  }
  const double scale_p = std::max(pbar.squaredNorm(), cp_raw.trace() / wsum) * wsum;
  const double scale_q = std::max(big_pbar.squaredNorm(), cq_raw.trace() / wsum) * wsum;
  CheckSpread(cp_raw, scale_p, options.degeneracy_tolerance, "gimbal", true);
  CheckSpread(cq_raw, scale_q, options.degeneracy_tolerance, "reference", true);

  RotationFromCrossCovariance(options, s_raw, local_from_gimbal, s);
  // Eq. 3: T = R^-1 Pbar - pbar.
  *translation_in_gimbal = local_from_gimbal->transpose() * big_pbar - pbar;
  if (s->reflection_corrected) s->message = "the plain SVD solution was a reflection; corrected";
}

void AlignDirections(const ClosedFormOptions& options, const Eigen::Matrix3Xd& p,
                     const Eigen::Matrix3Xd& big_p, const Eigen::VectorXd& w,
                     Eigen::Matrix3d* local_from_gimbal, ClosedFormSummary* summary) {
  CheckInputs(p, big_p, w, "closed form (directions)");
  ClosedFormSummary local_summary;
  ClosedFormSummary* s = summary ? summary : &local_summary;
  *s = ClosedFormSummary();
  s->num_points = static_cast<int>(p.cols());
  s->translation_estimated = false;
  const Eigen::Matrix3d cross = p * w.asDiagonal() * big_p.transpose();
  CheckSpread(p * w.asDiagonal() * p.transpose(), 0.0, options.degeneracy_tolerance, "gimbal", false);
  CheckSpread(big_p * w.asDiagonal() * big_p.transpose(), 0.0, options.degeneracy_tolerance,
              "reference", false);
  RotationFromCrossCovariance(options, cross, local_from_gimbal, s);
  s->message = "references are directions: rotation only, translation not estimated (T = 0)";
}

void EstimateClosedForm(const ClosedFormOptions& options, const ObservationSet& set,
                        double pitch_offset_deg, Calibration* calibration,
                        ClosedFormSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid closed-form options: " + error);
  const int n = set.size();
  int num_positions = 0;
  for (const Observation& o : set.observations) num_positions += o.reference_is_direction ? 0 : 1;

  calibration->convention = set.convention;
  calibration->pitch_offset_deg = pitch_offset_deg;
  const bool use_positions = num_positions >= 3;
  const int m = use_positions ? num_positions : n;
  Eigen::Matrix3Xd p(3, m), big_p(3, m);
  Eigen::VectorXd w(m);
  int k = 0;
  for (const Observation& o : set.observations) {
    if (use_positions && o.reference_is_direction) continue;
    const Eigen::Vector3d u =
        UnitVectorFromAzEl(o.gimbal_az_deg, o.gimbal_el_deg + pitch_offset_deg, set.convention);
    if (use_positions) {
      // Paper step 3: rho_i u_i, with the reference range as proxy for a missing laser range.
      const double rho = o.has_gimbal_range() ? o.gimbal_range : o.target_in_local.norm();
      p.col(k) = rho * u;
      big_p.col(k) = o.target_in_local;
    } else {
      p.col(k) = u;
      big_p.col(k) = o.target_in_local.normalized();
    }
    w[k] = o.weight;
    ++k;
  }
  if (use_positions) {
    AlignPointSets(options, p, big_p, w, &calibration->local_from_gimbal,
                   &calibration->translation_in_gimbal, summary);
    if (summary && num_positions < n) {
      summary->message += (summary->message.empty() ? "" : "; ") + std::to_string(n - num_positions) +
                          " direction-only reference(s) left out of the closed form";
    }
  } else {
    AlignDirections(options, p, big_p, w, &calibration->local_from_gimbal, summary);
    calibration->translation_in_gimbal.setZero();
  }
}

}  // namespace eocal
