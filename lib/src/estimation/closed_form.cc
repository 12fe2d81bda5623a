#include "eocal/closed_form.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <atomic>
#include <cmath>
#include <vector>

#include "estimation/point_batch.h"

namespace eocal {

bool ClosedFormOptions::IsValid(std::string* error) const {
  if (!(degeneracy_tolerance > 0.0 && degeneracy_tolerance < 1.0)) {
    *error = "degeneracy_tolerance must be in (0, 1)";
    return false;
  }
  if (num_threads < 1 || num_threads > 1024) {
    *error = "num_threads must be in [1, 1024]";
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

// Checks that a weighted scatter (centred or not) spans at least a plane. With eigenvalues
// l1 >= l2 >= l3, the trace is within [l1, 3 l1] and the sum of the principal 2x2 minors within
// [l1 l2, 3 l1 l2], so minors / trace^2 measures l2 / l1 to within a factor of 10 without an
// eigen-decomposition (which costs more than the rest of a small closed form).
void CheckSpread(const Eigen::Matrix3d& c, double scale2, double tolerance, const char* set_name,
                 bool centred) {
  const double trace = c(0, 0) + c(1, 1) + c(2, 2);
  const double minors = (c(0, 0) * c(1, 1) - c(0, 1) * c(0, 1)) +
                        (c(0, 0) * c(2, 2) - c(0, 2) * c(0, 2)) +
                        (c(1, 1) * c(2, 2) - c(1, 2) * c(1, 2));
  const double tol2 = tolerance * tolerance;
  if (centred && !(trace > tol2 * scale2)) {
    throw Error(
        std::string("the ") + set_name + " points are coincident: they do not determine a rotation",
        "use at least 3 distinct, well-separated reference targets");
  }
  if (!(minors > tol2 * trace * trace)) {
    throw Error(std::string("the ") + set_name +
                    (centred ? " points are collinear" : " directions are all parallel") +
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

void ClosedFormAccumulator::Add(const Eigen::Vector3d& p, const Eigen::Vector3d& q, double w) {
  if (n_ == 0) {
    shift_p_ = p;
    shift_q_ = q;
  }
  ++n_;
  const double a0 = p[0] - shift_p_[0], a1 = p[1] - shift_p_[1], a2 = p[2] - shift_p_[2];
  const double b0 = q[0] - shift_q_[0], b1 = q[1] - shift_q_[1], b2 = q[2] - shift_q_[2];
  const double wa0 = w * a0, wa1 = w * a1, wa2 = w * a2;
  const double wb0 = w * b0, wb1 = w * b1, wb2 = w * b2;
  wsum_ += w;
  sum_p_[0] += wa0, sum_p_[1] += wa1, sum_p_[2] += wa2;
  sum_q_[0] += wb0, sum_q_[1] += wb1, sum_q_[2] += wb2;
  // Cross moments (9) and the upper triangles of the two scatters (6 each; mirrored in Solve()).
  sum_pq_(0, 0) += wa0 * b0, sum_pq_(0, 1) += wa0 * b1, sum_pq_(0, 2) += wa0 * b2;
  sum_pq_(1, 0) += wa1 * b0, sum_pq_(1, 1) += wa1 * b1, sum_pq_(1, 2) += wa1 * b2;
  sum_pq_(2, 0) += wa2 * b0, sum_pq_(2, 1) += wa2 * b1, sum_pq_(2, 2) += wa2 * b2;
  sum_pp_(0, 0) += wa0 * a0, sum_pp_(0, 1) += wa0 * a1, sum_pp_(0, 2) += wa0 * a2;
  sum_pp_(1, 1) += wa1 * a1, sum_pp_(1, 2) += wa1 * a2, sum_pp_(2, 2) += wa2 * a2;
  sum_qq_(0, 0) += wb0 * b0, sum_qq_(0, 1) += wb0 * b1, sum_qq_(0, 2) += wb0 * b2;
  sum_qq_(1, 1) += wb1 * b1, sum_qq_(1, 2) += wb1 * b2, sum_qq_(2, 2) += wb2 * b2;
}

void ClosedFormAccumulator::AddColumns(const Eigen::Ref<const Eigen::Matrix3Xd>& p,
                                       const Eigen::Ref<const Eigen::Matrix3Xd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& w) {
  const Eigen::Index n = p.cols();
  if (n == 0) return;
  if (n_ == 0) {
    shift_p_ = p.col(0);
    shift_q_ = q.col(0);
  }
  // Local accumulators (kept in registers), folded into the members at the end.
  double ws = 0, sp[3] = {0, 0, 0}, sq[3] = {0, 0, 0}, pq[9] = {}, pp[6] = {}, qq[6] = {};
  const double s0 = shift_p_[0], s1 = shift_p_[1], s2 = shift_p_[2];
  const double t0 = shift_q_[0], t1 = shift_q_[1], t2 = shift_q_[2];
  const double* pd = p.data();
  const double* qd = q.data();
  const Eigen::Index ps = p.outerStride(), qs = q.outerStride();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double* pc = pd + i * ps;
    const double* qc = qd + i * qs;
    const double wi = w[i];
    const double a0 = pc[0] - s0, a1 = pc[1] - s1, a2 = pc[2] - s2;
    const double b0 = qc[0] - t0, b1 = qc[1] - t1, b2 = qc[2] - t2;
    const double wa0 = wi * a0, wa1 = wi * a1, wa2 = wi * a2;
    const double wb0 = wi * b0, wb1 = wi * b1, wb2 = wi * b2;
    ws += wi;
    sp[0] += wa0, sp[1] += wa1, sp[2] += wa2;
    sq[0] += wb0, sq[1] += wb1, sq[2] += wb2;
    pq[0] += wa0 * b0, pq[1] += wa0 * b1, pq[2] += wa0 * b2;
    pq[3] += wa1 * b0, pq[4] += wa1 * b1, pq[5] += wa1 * b2;
    pq[6] += wa2 * b0, pq[7] += wa2 * b1, pq[8] += wa2 * b2;
    pp[0] += wa0 * a0, pp[1] += wa0 * a1, pp[2] += wa0 * a2;
    pp[3] += wa1 * a1, pp[4] += wa1 * a2, pp[5] += wa2 * a2;
    qq[0] += wb0 * b0, qq[1] += wb0 * b1, qq[2] += wb0 * b2;
    qq[3] += wb1 * b1, qq[4] += wb1 * b2, qq[5] += wb2 * b2;
  }
  wsum_ += ws;
  for (int k = 0; k < 3; ++k) sum_p_[k] += sp[k], sum_q_[k] += sq[k];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) sum_pq_(r, c) += pq[3 * r + c];
  const int upper[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
  for (int k = 0; k < 6; ++k) {
    sum_pp_(upper[k][0], upper[k][1]) += pp[k];
    sum_qq_(upper[k][0], upper[k][1]) += qq[k];
  }
  n_ += static_cast<int>(n);
}

void ClosedFormAccumulator::Merge(const ClosedFormAccumulator& other) {
  if (other.n_ == 0) return;
  if (n_ == 0) {
    *this = other;
    return;
  }
  // The other's sums are about its own shifts: p - shift_p_ = (p - other.shift_p_) + d.
  const Eigen::Vector3d d = other.shift_p_ - shift_p_, e = other.shift_q_ - shift_q_;
  const double ws = other.wsum_;
  const Eigen::Vector3d& sp = other.sum_p_;
  const Eigen::Vector3d& sq = other.sum_q_;
  const Eigen::Matrix3d pp = other.sum_pp_.selfadjointView<Eigen::Upper>();
  const Eigen::Matrix3d qq = other.sum_qq_.selfadjointView<Eigen::Upper>();
  sum_pq_ += other.sum_pq_ + sp * e.transpose() + d * sq.transpose() + ws * d * e.transpose();
  sum_pp_ += pp + sp * d.transpose() + d * sp.transpose() + ws * d * d.transpose();
  sum_qq_ += qq + sq * e.transpose() + e * sq.transpose() + ws * e * e.transpose();
  sum_p_ += sp + ws * d;
  sum_q_ += sq + ws * e;
  wsum_ += ws;
  n_ += other.n_;
}

void ClosedFormAccumulator::Solve(const ClosedFormOptions& options,
                                  Eigen::Matrix3d* local_from_gimbal,
                                  Eigen::Vector3d* translation_in_gimbal,
                                  ClosedFormSummary* summary) const {
  if (n_ < 3) {
    throw Error("closed form: " + std::to_string(n_) +
                    " usable point(s); at least 3 non-collinear points are needed",
                "observe at least 3 well-separated reference targets");
  }
  if (!(wsum_ > 0.0 && std::isfinite(wsum_)) || !sum_pq_.allFinite() || !sum_pp_.allFinite() ||
      !sum_qq_.allFinite()) {
    throw Error("closed form: a point coordinate or weight is not finite (NaN or infinity)");
  }
  ClosedFormSummary local_summary;
  ClosedFormSummary* s = summary ? summary : &local_summary;
  *s = ClosedFormSummary();
  s->num_points = n_;
  // Eq. 3: weighted centroids (in the shifted coordinates, then shifted back).
  const Eigen::Vector3d ap = sum_p_ / wsum_, aq = sum_q_ / wsum_;
  const Eigen::Vector3d pbar = shift_p_ + ap, big_pbar = shift_q_ + aq;
  // Eq. 4: S = sum_i w_i (p_i - pbar)(P_i - Pbar)^T, and the two scatters for the checks.
  const Eigen::Matrix3d cross = sum_pq_ - wsum_ * ap * aq.transpose();
  const Eigen::Matrix3d pp = sum_pp_.selfadjointView<Eigen::Upper>();
  const Eigen::Matrix3d qq = sum_qq_.selfadjointView<Eigen::Upper>();
  const Eigen::Matrix3d scatter_p = pp - wsum_ * ap * ap.transpose();
  const Eigen::Matrix3d scatter_q = qq - wsum_ * aq * aq.transpose();
  const double scale_p = std::max(pbar.squaredNorm(), scatter_p.trace() / wsum_) * wsum_;
  const double scale_q = std::max(big_pbar.squaredNorm(), scatter_q.trace() / wsum_) * wsum_;
  CheckSpread(scatter_p, scale_p, options.degeneracy_tolerance, "gimbal", true);
  CheckSpread(scatter_q, scale_q, options.degeneracy_tolerance, "reference", true);
  RotationFromCrossCovariance(options, cross, local_from_gimbal, s);
  // Eq. 3: T = R^-1 Pbar - pbar.
  *translation_in_gimbal = local_from_gimbal->transpose() * big_pbar - pbar;
  if (s->reflection_corrected) s->message = "the plain SVD solution was a reflection; corrected";
}

void AlignPointSets(const ClosedFormOptions& options, const Eigen::Matrix3Xd& p,
                    const Eigen::Matrix3Xd& big_p, const Eigen::VectorXd& w,
                    Eigen::Matrix3d* local_from_gimbal, Eigen::Vector3d* translation_in_gimbal,
                    ClosedFormSummary* summary) {
  CheckInputs(p, big_p, w, "closed form");
  ClosedFormAccumulator accumulator;
  accumulator.AddColumns(p, big_p, w);
  accumulator.Solve(options, local_from_gimbal, translation_in_gimbal, summary);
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
  CheckSpread(p * w.asDiagonal() * p.transpose(), 0.0, options.degeneracy_tolerance, "gimbal",
              false);
  CheckSpread(big_p * w.asDiagonal() * big_p.transpose(), 0.0, options.degeneracy_tolerance,
              "reference", false);
  RotationFromCrossCovariance(options, cross, local_from_gimbal, s);
  s->message = "references are directions: rotation only, translation not estimated (T = 0)";
}

ClosedFormPoints MakeClosedFormPoints(const ObservationSet& set, double pitch_offset_deg) {
  int num_positions = 0;
  int num_unmasked = 0;
  for (const Observation& o : set.observations) {
    if (o.masked()) continue;
    ++num_unmasked;
    num_positions += o.reference_is_direction ? 0 : 1;
  }
  ClosedFormPoints pts;
  pts.positions = num_positions >= 3;
  pts.num_left_out = pts.positions ? num_unmasked - num_positions : 0;
  const int m = pts.positions ? num_positions : num_unmasked;
  pts.in_gimbal.resize(3, m);
  pts.in_local.resize(3, m);
  pts.weights.resize(m);
  const double scale = WeightNormalization(set);
  int k = 0;
  for (const Observation& o : set.observations) {
    if (o.masked() || (pts.positions && o.reference_is_direction)) continue;
    const Eigen::Vector3d u =
        UnitVectorFromAzEl(o.gimbal_az_deg, o.gimbal_el_deg + pitch_offset_deg, set.convention);
    if (pts.positions) {
      // Paper step 3: rho_i u_i, with the reference range as proxy for a missing laser range.
      const double rho = o.has_gimbal_range() ? o.gimbal_range : o.target_in_local.norm();
      pts.in_gimbal.col(k) = rho * u;
      pts.in_local.col(k) = o.target_in_local;
    } else {
      pts.in_gimbal.col(k) = u;
      pts.in_local.col(k) = o.target_in_local.normalized();
    }
    pts.weights[k] = o.weight * scale;
    ++k;
  }
  return pts;
}

void SolveClosedForm(const ClosedFormOptions& options, const ClosedFormPoints& pts,
                     Eigen::Matrix3d* local_from_gimbal, Eigen::Vector3d* translation_in_gimbal,
                     ClosedFormSummary* summary) {
  if (pts.positions) {
    AlignPointSets(options, pts.in_gimbal, pts.in_local, pts.weights, local_from_gimbal,
                   translation_in_gimbal, summary);
    if (summary && pts.num_left_out > 0) {
      summary->message += (summary->message.empty() ? "" : "; ") +
                          std::to_string(pts.num_left_out) +
                          " direction-only reference(s) left out of the closed form";
    }
  } else {
    AlignDirections(options, pts.in_gimbal, pts.in_local, pts.weights, local_from_gimbal, summary);
    translation_in_gimbal->setZero();
  }
}

namespace {

// The position pairs of MakeClosedFormPoints() accumulated without building the point matrices,
// on up to num_threads chunks; counts the unmasked direction-only references it leaves out.
ClosedFormAccumulator AccumulatePositions(const ObservationSet& set, double pitch_offset_deg,
                                          int num_threads, int* num_directions) {
  const double scale = WeightNormalization(set);
  std::atomic<int> directions{0};
  const ClosedFormAccumulator positions = internal::AccumulateInParallel(
      set.size(), num_threads, [&](int begin, int end, internal::PointBatch* batch) {
        int chunk_directions = 0;
        for (int i = begin; i < end; ++i) {
          const Observation& o = set.observations[i];
          if (o.masked()) continue;
          if (o.reference_is_direction) {
            ++chunk_directions;
            continue;
          }
          const Eigen::Vector3d u = UnitVectorFromAzEl(
              o.gimbal_az_deg, o.gimbal_el_deg + pitch_offset_deg, set.convention);
          // Paper step 3: rho_i u_i, with the reference range as proxy for a missing laser range.
          const double rho = o.has_gimbal_range() ? o.gimbal_range : o.target_in_local.norm();
          batch->Add(rho * u, o.target_in_local, o.weight * scale);
        }
        directions += chunk_directions;
      });
  *num_directions = directions;
  return positions;
}

}  // namespace

void EstimateClosedForm(const ClosedFormOptions& options, const ObservationSet& set,
                        double pitch_offset_deg, Calibration* calibration,
                        ClosedFormSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid closed-form options: " + error);
  calibration->convention = set.convention;
  calibration->pitch_offset_deg = pitch_offset_deg;
  CheckEnoughObservations(set);
  try {
    int num_directions = 0;
    const ClosedFormAccumulator positions =
        AccumulatePositions(set, pitch_offset_deg, options.num_threads, &num_directions);
    if (positions.num_points() < 3) {
      // Fewer than 3 positions: every reference as a direction (rotation only).
      SolveClosedForm(options, MakeClosedFormPoints(set, pitch_offset_deg),
                      &calibration->local_from_gimbal, &calibration->translation_in_gimbal,
                      summary);
      return;
    }
    positions.Solve(options, &calibration->local_from_gimbal, &calibration->translation_in_gimbal,
                    summary);
    if (summary && num_directions > 0) {
      summary->message += (summary->message.empty() ? "" : "; ") + std::to_string(num_directions) +
                          " direction-only reference(s) left out of the closed form";
    }
  } catch (const Error& e) {
    RethrowForSet(set, e);
  }
}

}  // namespace eocal
