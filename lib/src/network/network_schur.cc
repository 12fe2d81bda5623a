// The network's own Levenberg-Marquardt solver (network.h): analytic Jacobians of each reading
// (EvaluatePointingResidualsAnalytic(), pointing_residual.h, with the target as a parameter),
// the normal equations built target by target on every core, each target's 3 x 3 block
// eliminated on the spot (the Schur complement: S = U - sum W^T V^-1 W) so that only the
// trackers' n T x n T system is solved (n the block: 7, and the terms the trackers list), then
// each target back-substituted. A robust loss weights each reading by rho'(|r|^2) (iteratively
// reweighted). Its passes are the linearisation, the back-substitution and the trial cost, each
// one sweep over the observations.
#include "network/network_schur.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "base/parallel.h"
#include "base/small_angle.h"
#include "eocal/angles.h"

namespace eocal {
namespace internal {
namespace {

using Theta = TrackerTheta;

// Rx(a), Ry(b), Rz(c) and their derivatives (per radian).
void AxisRotations(const Theta& theta, Eigen::Matrix3d r[3], Eigen::Matrix3d dr[3]) {
  const double a = theta[0] * kRadPerDeg, b = theta[1] * kRadPerDeg, c = theta[2] * kRadPerDeg;
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
  const double cc = std::cos(c), sc = std::sin(c);
  r[0] << 1, 0, 0, 0, ca, -sa, 0, sa, ca;
  dr[0] << 0, 0, 0, 0, -sa, -ca, 0, ca, -sa;
  r[1] << cb, 0, sb, 0, 1, 0, -sb, 0, cb;
  dr[1] << -sb, 0, cb, 0, 0, 0, -cb, 0, -sb;
  r[2] << cc, -sc, 0, sc, cc, 0, 0, 0, 1;
  dr[2] << -sc, -cc, 0, cc, -sc, 0, 0, 0, 0;
}

}  // namespace

TrackerFrame FrameOf(const NetworkTracker& tracker, const Theta& theta) {
  TrackerFrame f;
  f.nominal = tracker.nominal_in_site;
  f.local_from_site = tracker.local_from_site;
  f.convention = tracker.convention;
  Eigen::Matrix3d r[3], dr[3];
  AxisRotations(theta, r, dr);
  // R^T = Rx^T Ry^T Rz^T; its derivative over each angle, per degree.
  f.rt = r[0].transpose() * r[1].transpose() * r[2].transpose();
  f.drt[0] = dr[0].transpose() * r[1].transpose() * r[2].transpose() * kRadPerDeg;
  f.drt[1] = r[0].transpose() * dr[1].transpose() * r[2].transpose() * kRadPerDeg;
  f.drt[2] = r[0].transpose() * r[1].transpose() * dr[2].transpose() * kRadPerDeg;
  f.rt_m = f.rt * f.local_from_site;
  for (int k = 0; k < 3; ++k) f.t[k] = theta[3 + k];
  f.d_rad = theta[6] * kRadPerDeg;
  f.cos_d = std::cos(f.d_rad);
  f.sin_d = std::sin(f.d_rad);
  f.with_terms = !tracker.terms.empty();
  for (int k = 0; k < kNumTerms; ++k)
    if (tracker.terms.Contains(k)) f.block.column[k] = kNumParameters + k;
  f.block.size = f.with_terms ? kMaxTrackerParameters : kNumParameters;
  if (!f.with_terms) return f;
  for (int k = 0; k < kNumAxisTerms; ++k) f.terms_rad[k] = theta[7 + k] / kArcsecPerRad;
  f.range_terms[0] = theta[7 + kTermRC];
  f.range_terms[1] = theta[7 + kTermRS] * 1e-6;
  f.frame = MakeAxisFrame(f.terms_rad);
  f.frame_derivatives = MakeAxisFrameDerivatives(f.frame);
  for (int k = 0; k < kNumTerms; ++k) f.fits[k] = tracker.terms.Contains(k);
  return f;
}

namespace {

// LineariseReading() with terms: p = R^T M (X - nominal) - T against the reading's rigorous
// direction, and the true range rho (1 + RS) + RC; the residuals and the direction's rows are
// calibrate's (pointing_residual.h's TermsResidualsAtPoint() and TermsAngleRows()).
int LineariseReadingWithTerms(const TrackerFrame& f, const PointingObservation& o,
                              const Eigen::Vector3d& local, ReadingRows* out, bool jacobians) {
  TermsGeometry g;
  const Eigen::Vector3d pv = f.rt * local - Eigen::Map<const Eigen::Vector3d>(f.t);
  for (int k = 0; k < 3; ++k) g.p[k] = pv[k];
  out->rows = TermsResidualsAtPoint(o, &f.d_rad, f.terms_rad, f.range_terms, f.frame, out->r, &g);
  if (!jacobians) return out->rows;
  const double s = o.angle_scale;
  const bool range = out->rows == 3;
  double grad[3][3];
  GnomonicGradientInPoint(g.p, g.m, g.ta, g.te, g.pa, g.pe, g.pm, s, range, g.norm, o.range_scale,
                          grad);
  double angle_rows[2][5];  // d r_az, d r_el / d (d, CA, NPAE, TF, TX), per radian
  TermsAngleRows(o, f.frame, f.frame_derivatives, g, angle_rows);
  const Eigen::Vector3d d_angle[3] = {f.drt[0] * local, f.drt[1] * local, f.drt[2] * local};
  for (int i = 0; i < out->rows; ++i) {
    const Eigen::Map<const Eigen::Vector3d> gi(grad[i]);
    const Eigen::Vector3d gx = f.rt_m.transpose() * gi;
    const double zero[5] = {};
    const double* direction = i < 2 ? angle_rows[i] : zero;
    for (int k = 0; k < 3; ++k) {
      out->jx[i][k] = gx[k];
      out->jt[i][k] = gi.dot(d_angle[k]);
      out->jt[i][3 + k] = -grad[i][k];
    }
    out->jt[i][6] = direction[0] * kRadPerDeg;
    // The block's terms: the tracker's, the others' 0.
    for (int k = kNumParameters; k < f.block.size; ++k) out->jt[i][k] = 0.0;
    const bool r = i == 2;
    const double by_term[kNumTerms] = {
        direction[1] / kArcsecPerRad, direction[2] / kArcsecPerRad,
        direction[3] / kArcsecPerRad, direction[4] / kArcsecPerRad,
        r ? -o.range_scale : 0.0,     r ? -o.range_scale * o.gimbal_range * 1e-6 : 0.0};
    for (int k = 0; k < kNumTerms; ++k)
      if (f.fits[k]) out->jt[i][f.block.column[k]] = by_term[k];
  }
  return out->rows;
}

}  // namespace

int LineariseReading(const TrackerFrame& f, const PointingObservation& o, const Eigen::Vector3d& x,
                     ReadingRows* out, bool jacobians) {
  // The residuals of EvaluatePointingResidualsAnalytic() (pointing_residual.h) with p = R^T X - T
  // for the target X - nominal: the gnomonic angles against u(a, e + d), and the range.
  const Eigen::Vector3d local = f.local_from_site * (x - f.nominal);
  if (f.with_terms) return LineariseReadingWithTerms(f, o, local, out, jacobians);
  const Eigen::Vector3d pv = f.rt * local - Eigen::Map<const Eigen::Vector3d>(f.t);
  const double p[3] = {pv[0], pv[1], pv[2]};
  const double ce = o.cos_el * f.cos_d - o.sin_el * f.sin_d;
  const double se = o.sin_el * f.cos_d + o.cos_el * f.sin_d;
  double m[3], ta[3], te[3];
  DirectionAndTangents(o.cos_az, o.sin_az, ce, se, f.convention, m, ta, te);
  const double pm = p[0] * m[0] + p[1] * m[1] + p[2] * m[2];
  const double pa = p[0] * ta[0] + p[1] * ta[1];
  const double pe = p[0] * te[0] + p[1] * te[1] + p[2] * te[2];
  const double s = o.angle_scale;
  out->r[0] = SmallAngleAtan2(pa, pm) * s;
  out->r[1] = SmallAngleAtan2(pe, pm) * s;
  const bool range = o.has_range;
  out->rows = range ? 3 : 2;
  const double norm = range ? pv.norm() : 0.0;
  if (range) out->r[2] = (norm - o.gimbal_range) * o.range_scale;
  if (!jacobians) return out->rows;
  double g[3][3];
  GnomonicGradientInPoint(p, m, ta, te, pa, pe, pm, s, range, norm, o.range_scale, g);
  const Eigen::Vector3d d_angle[3] = {f.drt[0] * local, f.drt[1] * local, f.drt[2] * local};
  // d r / d d (per radian; the range does not depend on d).
  const double dd[3] = {-s * pa * pe / (pa * pa + pm * pm), -s, 0.0};
  for (int i = 0; i < out->rows; ++i) {
    const Eigen::Map<const Eigen::Vector3d> gi(g[i]);
    const Eigen::Vector3d gx = f.rt_m.transpose() * gi;  // d r / d X = g^T R^T M
    for (int k = 0; k < 3; ++k) {
      out->jx[i][k] = gx[k];
      out->jt[i][k] = gi.dot(d_angle[k]);
      out->jt[i][3 + k] = -g[i][k];  // d p / d T = -I
    }
    out->jt[i][6] = dd[i] * kRadPerDeg;
    for (int k = kNumParameters; k < f.block.size; ++k) out->jt[i][k] = 0.0;  // the block's terms
  }
  return out->rows;
}

namespace {

constexpr int kBatch = 64;  // targets per rank update of the reduced system

// The first N columns of a reading's tracker rows.
template <int N>
using JtMap = Eigen::Map<const Eigen::Matrix<double, 3, N, Eigen::RowMajor>, 0,
                         Eigen::OuterStride<kMaxTrackerParameters>>;

// The block's terms a tracker does not fit are held: their rows and columns of the reduced system
// are the identity's (their step 0; the covariance leaves them out).
void HoldUnfittedTerms(const std::vector<TrackerFrame>& frames, int n, SchurSystem* out) {
  for (size_t k = 0; k < frames.size(); ++k)
    for (int t = 0; t < kNumTerms; ++t) {
      const int c = frames[k].block.column[t];
      if (c >= 0 && !frames[k].fits[t]) out->s(n * k + c, n * k + c) = 1.0;
    }
}

// The per-thread sums of BuildSchurSystem() for trackers' blocks of N: the reduced system's
// lower triangle, the trackers' diagonal (for the damping), the right side and the cost; and the
// batch of targets' rows (Y stacked, c stacked) awaiting a rank update.
template <int N>
struct Partial {
  Eigen::MatrixXd s, rows;
  Eigen::VectorXd b, diag, c_rows;
  std::vector<Eigen::Matrix<double, N, N>> u;  // each tracker's block, added to s at the end
  double cost = 0.0;
  int filled = 0;
  explicit Partial(int n)
      : s(Eigen::MatrixXd::Zero(n, n)),
        rows(Eigen::MatrixXd::Zero(3 * kBatch, n)),
        b(Eigen::VectorXd::Zero(n)),
        diag(Eigen::VectorXd::Zero(n)),
        c_rows(Eigen::VectorXd::Zero(3 * kBatch)),
        u(n / N, Eigen::Matrix<double, N, N>::Zero()) {}
  void Flush() {
    if (filled == 0) return;
    const auto r = rows.topRows(3 * filled);
    // (The blocks of s outside the trackers' own are the rank updates' alone.)
    s.selfadjointView<Eigen::Lower>().rankUpdate(r.transpose(), -1.0);
    b.noalias() += r.transpose() * c_rows.head(3 * filled);
    rows.topRows(3 * filled).setZero();
    filled = 0;
  }
};

// A reading's weight and cost under the loss (1 and |r|^2 / 2 without one).
double Weigh(const ceres::LossFunction* loss, const ReadingRows& rr, double* cost) {
  double sq = 0.0;
  for (int i = 0; i < rr.rows; ++i) sq += rr.r[i] * rr.r[i];
  if (loss == nullptr) {
    *cost += 0.5 * sq;
    return 1.0;
  }
  double rho[3];
  loss->Evaluate(sq, rho);
  *cost += 0.5 * rho[0];
  return rho[1];
}

// Target j's readings into the trackers' blocks and its own; its block eliminated into `part`.
template <int N>
void AddTarget(const SchurProblem& p, const std::vector<TrackerFrame>& frames,
               const std::vector<TargetBlock>& x, double lambda, int j, Partial<N>* part,
               SchurSystem* out) {
  const NetworkTarget& t = p.network->targets[j];
  const bool free = IsFreeTarget(t);
  Eigen::Matrix3d v = Eigen::Matrix3d::Zero();
  Eigen::Vector3d gx = Eigen::Vector3d::Zero();
  if (PriorInFit(*p.layout, t, j)) {  // the survey prior, under the readings' loss
    const Eigen::Vector3d sigma = t.SigmaInSite();
    ReadingRows prior;
    prior.rows = 3;
    const Eigen::Vector3d e = (x[j].position - t.surveyed_in_site).cwiseQuotient(sigma);
    for (int a = 0; a < 3; ++a) prior.r[a] = e[a];
    const double w = Weigh(p.loss, prior, &part->cost);
    v.diagonal() = w * sigma.cwiseInverse().cwiseAbs2();
    gx = w * e.cwiseQuotient(sigma);
  }
  const std::vector<int>& obs = p.layout->of_target[j];
  for (int i : obs) {
    const int k = p.network->observations[i].tracker;
    ReadingRows rr;
    LineariseReading(frames[k], p.reading(i), x[j].position, &rr, true);
    const double w = Weigh(p.loss, rr, &part->cost);
    rr.PadToThreeRows();
    const JtMap<N> jt(&rr.jt[0][0]);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> jx(&rr.jx[0][0]);
    const Eigen::Map<const Eigen::Vector3d> r(rr.r);
    part->u[k].noalias() += w * jt.transpose() * jt;
    part->b.template segment<N>(N * k).noalias() -= w * jt.transpose() * r;
    if (!free) continue;
    v.noalias() += w * jx.transpose() * jx;
    gx.noalias() += w * jx.transpose() * r;
    out->Y<N>(i).noalias() = w * jx.transpose() * jt;  // W, made L^-1 W below
  }
  if (!free) return;
  Eigen::Matrix3d vd = v;
  vd.diagonal() *= 1.0 + lambda;
  const Eigen::LLT<Eigen::Matrix3d> llt(vd);
  if (llt.info() != Eigen::Success)
    throw Error(p.network->source_name + ": target '" + t.id + "' is not determined",
                "give it readings from trackers that see it from different directions, or ranges");
  out->l[j] = llt.matrixL();
  const Eigen::Matrix3d l_inv =
      out->l[j].triangularView<Eigen::Lower>().solve(Eigen::Matrix3d(Eigen::Matrix3d::Identity()));
  out->c[j].noalias() = l_inv * gx;
  const int row = 3 * part->filled;
  for (int i : obs) {
    const int k = p.network->observations[i].tracker;
    const Eigen::Matrix<double, 3, N> w = out->Y<N>(i);
    out->Y<N>(i).noalias() = l_inv * w;
    part->rows.template block<3, N>(row, N * k) += out->Y<N>(i);
  }
  part->c_rows.template segment<3>(row) = out->c[j];
  if (++part->filled == kBatch) part->Flush();
}

template <int N>
void BuildSchurSystemOf(const SchurProblem& p, const std::vector<TrackerFrame>& frames,
                        const std::vector<TargetBlock>& x, double lambda, SchurSystem* out) {
  const int n = N * static_cast<int>(frames.size());
  const int targets = static_cast<int>(x.size());
  out->n = N;
  out->l.resize(targets);
  out->c.resize(targets);
  out->y.resize(3 * N * p.network->observations.size());
  std::vector<std::unique_ptr<Partial<N>>> parts;
  const int chunks = NumChunks(targets, p.num_threads, 2000);
  for (int k = 0; k < chunks; ++k) parts.push_back(std::make_unique<Partial<N>>(n));
  ParallelForChunks(targets, chunks, [&](int chunk, int begin, int end) {
    Partial<N>& part = *parts[chunk];
    for (int j = begin; j < end; ++j) AddTarget<N>(p, frames, x, lambda, j, &part, out);
    part.Flush();
    for (size_t k = 0; k < part.u.size(); ++k) {
      part.s.template block<N, N>(N * k, N * k) += part.u[k];
      part.diag.template segment<N>(N * k) += part.u[k].diagonal();  // the damping's scale
    }
  });
  Partial<N>& sum = *parts[0];
  for (int k = 1; k < chunks; ++k) {
    sum.s += parts[k]->s, sum.b += parts[k]->b, sum.diag += parts[k]->diag;
    sum.cost += parts[k]->cost;
  }
  out->s = sum.s.template selfadjointView<Eigen::Lower>();
  out->s.diagonal() += lambda * sum.diag;
  HoldUnfittedTerms(frames, N, out);
  out->b = sum.b;
  out->cost = sum.cost;
}

}  // namespace

void BuildSchurSystem(const SchurProblem& p, const std::vector<TrackerFrame>& frames,
                      const std::vector<TargetBlock>& x, double lambda, SchurSystem* out) {
  WithBlockSize(p.block.size, [&](auto size) {
    BuildSchurSystemOf<decltype(size)::value>(p, frames, x, lambda, out);
  });
}

std::vector<TrackerFrame> FramesOf(const Network& network, const std::vector<Theta>& theta) {
  std::vector<TrackerFrame> frames;
  const TrackerBlock block = TrackerBlockOf(network);
  for (size_t k = 0; k < theta.size(); ++k) {
    frames.push_back(FrameOf(network.trackers[k], theta[k]));
    frames.back().block = block;
  }
  return frames;
}

void AddTrackerStep(const TrackerBlock& block, const Eigen::VectorXd& d, int offset,
                    TrackerTheta* theta) {
  theta->head<kNumParameters>() += d.segment<kNumParameters>(offset);
  for (int t = 0; t < kNumTerms; ++t)
    if (block.column[t] >= 0) (*theta)[kNumParameters + t] += d[offset + block.column[t]];
}

namespace {

// The step of every target from the trackers' step: d_x = -L^-T (c + Y d_theta).
template <int N>
void BackSubstituteOf(const SchurProblem& p, const SchurSystem& sys, const Eigen::VectorXd& d_theta,
                      const std::vector<TargetBlock>& x, std::vector<TargetBlock>* trial) {
  const int targets = static_cast<int>(x.size());
  ParallelFor(targets, p.num_threads, [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      (*trial)[j] = x[j];
      if (!IsFreeTarget(p.network->targets[j])) continue;
      Eigen::Vector3d rhs = sys.c[j];
      for (int i : p.layout->of_target[j])
        rhs.noalias() += sys.Y<N>(i) * d_theta.segment<N>(N * p.network->observations[i].tracker);
      (*trial)[j].position -= sys.l[j].transpose().triangularView<Eigen::Upper>().solve(rhs);
    }
  });
}

void BackSubstitute(const SchurProblem& p, const SchurSystem& sys, const Eigen::VectorXd& d_theta,
                    const std::vector<TargetBlock>& x, std::vector<TargetBlock>* trial) {
  WithBlockSize(sys.n, [&](auto size) {
    BackSubstituteOf<decltype(size)::value>(p, sys, d_theta, x, trial);
  });
}

// The Newton decrement of the step: the squared length of the whole step (trackers and targets)
// in sigmas, g^T H^-1 g = sum_j |c_j|^2 + b^T d_theta (the block elimination of H; to within the
// damping). A step of decrement delta^2 is delta sigma long in the metric of the information,
// and lowers the cost by delta^2 / 2: below the tolerance's square the remaining error is well
// below what the data determine.
double Decrement(const SchurProblem& p, const SchurSystem& sys, const Eigen::VectorXd& d_theta) {
  double sum = sys.b.dot(d_theta);
  for (size_t j = 0; j < sys.c.size(); ++j)
    if (IsFreeTarget(p.network->targets[j])) sum += sys.c[j].squaredNorm();
  return sum;
}

}  // namespace

std::vector<PointingObservation> SolverObservations(const Network& network, int num_threads) {
  std::vector<PointingObservation> out(network.observations.size());
  ParallelFor(static_cast<int>(out.size()), num_threads, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) out[i] = SolverObservation(network, network.observations[i]);
  });
  return out;
}

void SolveNetworkSchur(const Network& network, const NetworkOptions& options,
                       const NetworkLayout& layout,
                       const std::vector<PointingObservation>& observations,
                       std::vector<Theta>* theta, std::vector<TargetBlock>* targets,
                       SolveMemory* memory, NetworkResult* result, double step_tolerance) {
  std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options));
  const SchurProblem p{
      &network, &layout, &observations, loss.get(), options.num_threads, TrackerBlockOf(network)};
  double lambda = 1e-4;  // sys's damping
  SchurSystem sys, next;
  sys.y.swap(memory->system.y);
  memory->at_solution = false;
  BuildSchurSystem(p, FramesOf(network, *theta), *targets, lambda, &sys);
  result->initial_cost = result->final_cost = sys.cost;
  std::vector<TargetBlock> trial(targets->size());
  result->converged = false;
  result->termination = "the iteration limit was reached";
  int iteration = 0;
  const double small_cost = 0.5 * step_tolerance * step_tolerance;  // of a step that long
  char converged[96];
  std::snprintf(converged, sizeof converged, "the step is below %g sigma (its Newton decrement)",
                step_tolerance);
  bool sys_valid = true;  // sys.y holds the blocks of sys's point
  // Each trial point is linearised at once (its cost comes with it): accepted, it is the next
  // iteration's system; rejected, the current point is linearised again with more damping.
  // Within a sigma of the minimum the steps are Gauss-Newton's (no damping): the last system is
  // then the covariance's.
  while (iteration < options.max_iterations) {
    ++iteration;
    const Eigen::VectorXd d_theta = sys.s.ldlt().solve(sys.b);
    const double decrement = Decrement(p, sys, d_theta);
    if (decrement <= step_tolerance * step_tolerance) {
      result->converged = true;
      result->termination = converged;
      break;
    }
    BackSubstitute(p, sys, d_theta, *targets, &trial);
    std::vector<Theta> theta_trial = *theta;
    for (size_t k = 0; k < theta->size(); ++k)
      AddTrackerStep(p.block, d_theta, p.block.size * static_cast<int>(k), &theta_trial[k]);
    const double next_lambda = decrement < 1.0 ? 0.0 : std::max(lambda / 3.0, 1e-12);
    next.y.swap(sys.y);  // the current blocks are spent: the back-substitution is done
    BuildSchurSystem(p, FramesOf(network, theta_trial), trial, next_lambda, &next);
    // A change of the cost below that of a step of the tolerance's length is the minimum to
    // within it (and to within the cost's rounding, some 1e-8 at a million readings).
    const bool small = std::abs(next.cost - sys.cost) <= small_cost;
    if (next.cost <= sys.cost) {
      *theta = theta_trial;
      targets->swap(trial);
      std::swap(sys, next);
      result->final_cost = sys.cost;
      lambda = next_lambda;
    } else if (small) {
      sys_valid = false;  // its blocks went to the rejected trial's
    } else {
      if ((lambda = std::max(5.0 * lambda, 1e-6)) > 1e12) {
        result->converged = true;  // no step decreases the cost: the minimum, to rounding
        result->termination = "no step decreases the cost (the minimum, to rounding)";
        sys_valid = false;
        break;
      }
      sys.y.swap(next.y);
      BuildSchurSystem(p, FramesOf(network, *theta), *targets, lambda, &sys);
      continue;
    }
    if (small) {
      result->converged = true;
      result->termination = converged;
      break;
    }
  }
  memory->at_solution = sys_valid && lambda == 0.0 && loss == nullptr;
  std::swap(memory->system, sys);
  result->num_iterations = iteration;
}

}  // namespace internal
}  // namespace eocal
