// The network's least-squares problem as Ceres solves it, the benchmark's baseline
// (NetworkOptions::Solver::kCeres; the 7-parameter model only): one autodiff residual block per
// reading over its tracker's 7 parameters and its target's position, one prior block per known
// target with a sigma; the targets in the first elimination group (SPARSE_SCHUR). Then, for either
// solver, the normal matrix at the solution and its Schur complement for the covariance marginal
// over the targets.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>

#include "base/parallel.h"
#include "eocal/angles.h"
#include "eocal/error.h"
#include "estimation/reliability.h"
#include "network/network_internal.h"
#include "network/network_schur.h"

namespace eocal {
namespace internal {
namespace {

using Theta = TrackerTheta;

struct PriorCost {
  Eigen::Vector3d surveyed;
  Eigen::Vector3d inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = (x[k] - surveyed[k]) * inv_sigma[k];
    return true;
  }
};

// The reading of a target X (site frame) by a tracker of parameters theta = (roll, pitch, yaw
// deg, T, d deg) at `nominal`: the residuals of pointing_residual.h, p = R^T M (X - nominal) - T
// against u(a, e + d), R = Rz(yaw) Ry(pitch) Rx(roll) (conventions.md) as a quaternion.
template <int kRows>
struct ReadingCost {
  PointingObservation o;
  Eigen::Vector3d nominal;
  Eigen::Matrix3d local_from_site;
  AzimuthConvention convention;

  template <typename T>
  bool operator()(const T* theta, const T* x, T* residuals) const {
    using std::cos;
    using std::sin;
    const T k = T(kRadPerDeg / 2);
    const T cr = cos(theta[0] * k), sr = sin(theta[0] * k);
    const T cp = cos(theta[1] * k), sp = sin(theta[1] * k);
    const T cy = cos(theta[2] * k), sy = sin(theta[2] * k);
    // q = qz(yaw) qy(pitch) qx(roll), Hamilton, scalar first.
    const T q[4] = {cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                    cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr};
    const T d[3] = {x[0] - nominal[0], x[1] - nominal[1], x[2] - nominal[2]};
    T local[3];
    for (int a = 0; a < 3; ++a)
      local[a] = local_from_site(a, 0) * d[0] + local_from_site(a, 1) * d[1] +
                 local_from_site(a, 2) * d[2];
    T p[3];
    RotateByConjugate(q, local, p);
    for (int a = 0; a < 3; ++a) p[a] -= theta[3 + a];
    const T dd = theta[6] * T(kRadPerDeg);
    const T cd = cos(dd), sd = sin(dd);
    const T ce = o.cos_el * cd - o.sin_el * sd, se = o.sin_el * cd + o.cos_el * sd;
    T m[3], t_az[3], t_el[3];
    DirectionAndTangents(o.cos_az, o.sin_az, ce, se, convention, m, t_az, t_el);
    GnomonicResiduals(o, p, m, t_az, t_el, T(o.gimbal_range), residuals);
    return true;
  }
};

// The cost of a reading (ReadingCost<3> with a measured range, else <2>), autodiff.
ceres::CostFunction* MakeReadingCost(const NetworkTracker& tracker, const PointingObservation& p) {
  if (p.has_range)
    return new ceres::AutoDiffCostFunction<ReadingCost<3>, 3, 7, 3>(new ReadingCost<3>{
        p, tracker.nominal_in_site, tracker.local_from_site, tracker.convention});
  return new ceres::AutoDiffCostFunction<ReadingCost<2>, 2, 7, 3>(
      new ReadingCost<2>{p, tracker.nominal_in_site, tracker.local_from_site, tracker.convention});
}

ceres::CostFunction* ReadingCostOf(const Network& network, const NetworkObservation& o) {
  return MakeReadingCost(network.trackers[o.tracker], SolverObservation(network, o));
}

}  // namespace

ceres::LossFunction* MakeLoss(const NetworkOptions& options) {
  const double s = options.loss_scale;
  switch (options.loss) {
    case LossType::kNone:
      return nullptr;
    case LossType::kHuber:
      return new ceres::HuberLoss(s);
    case LossType::kSoftL1:
      return new ceres::SoftLOneLoss(s);
    case LossType::kArctan:
      return new ceres::ArctanLoss(s);
    case LossType::kTukey:
      return new ceres::TukeyLoss(s);
    default:
      return new ceres::CauchyLoss(s);
  }
}

void SolveNetwork(const Network& network, const NetworkOptions& options,
                  const NetworkLayout& layout, std::vector<Theta>* theta,
                  std::vector<TargetBlock>* targets, NetworkResult* result) {
  if (TrackerBlockSize(network) != 7)
    throw Error(
        "the Ceres formulation of the network (the benchmark's baseline) has the 7 "
        "parameters only",
        "use the network's own solver (NetworkOptions::Solver::kSchur) for terms");
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (size_t j = 0; j < targets->size(); ++j) {
    double* x = (*targets)[j].position.data();
    const NetworkTarget& t = network.targets[j];
    problem.AddParameterBlock(x, 3);
    ordering->AddElementToGroup(x, 0);
    if (!IsFreeTarget(t)) {
      problem.SetParameterBlockConstant(x);
    } else if (PriorInFit(layout, t, static_cast<int>(j))) {  // under the readings' loss
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(new PriorCost{
                                   t.surveyed_in_site, t.SigmaInSite().cwiseInverse()}),
                               MakeLoss(options), x);
    }
  }
  for (Theta& th : *theta) {
    problem.AddParameterBlock(th.data(), 7);
    ordering->AddElementToGroup(th.data(), 1);
  }
  for (const std::vector<int>& of_target : layout.of_target) {
    for (int i : of_target) {
      const NetworkObservation& o = network.observations[i];
      problem.AddResidualBlock(ReadingCostOf(network, o), MakeLoss(options),
                               (*theta)[o.tracker].data(), (*targets)[o.target].position.data());
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.max_num_iterations = options.max_iterations;
  so.num_threads = options.num_threads;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  result->converged = summary.termination_type == ceres::CONVERGENCE;
  result->termination = summary.message;
  result->num_iterations = static_cast<int>(summary.iterations.size()) - 1;
  result->initial_cost = summary.initial_cost;
  result->final_cost = summary.final_cost;
}

namespace {

// The readings of the fit (`layout`; their residuals ClassifyReadings() computed): each
// tracker's count and the RMS of their angle residuals on the sky (arcsec).
void ReadingStatistics(const SchurProblem& p, NetworkResult* result) {
  for (const std::vector<int>& of_target : p.layout->of_target)
    for (int i : of_target) result->readings[i].in_fit = true;
  std::vector<double> sum(result->trackers.size(), 0.0);
  std::vector<int> count(result->trackers.size(), 0);
  for (size_t i = 0; i < result->readings.size(); ++i) {
    const NetworkReadingResidual& r = result->readings[i];
    if (!r.in_fit) continue;
    const int k = p.network->observations[i].tracker;
    sum[k] += r.az_arcsec * r.az_arcsec + r.el_arcsec * r.el_arcsec;
    ++count[k];
  }
  for (size_t k = 0; k < result->trackers.size(); ++k) {
    result->trackers[k].num_observations = count[k];
    result->trackers[k].sky_rms_arcsec = count[k] > 0 ? std::sqrt(sum[k] / count[k]) : 0.0;
  }
}

// The a priori covariance of a target and its trackers' parameters, as a reading's test needs
// it (reliability.h's r = 1 - a^T N^-1 a): C (all trackers), and for a free target L (its block
// V = L L^T), (Y C) (3 x n per tracker: C_xk = -L^-T (Y C)_k) and I + Y C Y^T
// (C_xx = L^-T (I + Y C Y^T) L^-1).
struct TargetAndTrackers {
  const Eigen::MatrixXd* c = nullptr;
  const Eigen::Matrix3d* l = nullptr;  // null: the target is held (exact)
  Eigen::Matrix<double, 3, Eigen::Dynamic> yc;
  Eigen::Matrix3d inner;
};

// Reading i's redundancy numbers and w-tests from its whitened rows a = (jt, jx): with
// B = jx L^-T, a C a^T = jt C_kk jt^T - 2 jt (Y C)_k^T B^T + B (I + Y C Y^T) B^T. The component
// of largest |w| = e / sqrt(r) and the smallest r go to *out, with its reliability by
// calibrate's Reliability() (reliability.h): MDB of the angles and range, bias-to-noise ratio.
template <int N>
void TestReading(const ReadingRows& rr, int k, const TargetAndTrackers& cov,
                 const PointingObservation& o, double delta0, NetworkReadingResidual* out) {
  const Eigen::Map<const Eigen::Matrix<double, 3, N, Eigen::RowMajor>, 0,
                   Eigen::OuterStride<kMaxTrackerParameters>>
      jt(&rr.jt[0][0]);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> jx(&rr.jx[0][0]);
  Eigen::Matrix3d q = jt * cov.c->block<N, N>(N * k, N * k) * jt.transpose();
  if (cov.l != nullptr) {
    const Eigen::Matrix3d bt =
        cov.l->triangularView<Eigen::Lower>().solve(Eigen::Matrix3d(jx.transpose()));
    const Eigen::Matrix3d cross = jt * cov.yc.middleCols<N>(N * k).transpose() * bt;
    q += bt.transpose() * cov.inner * bt - cross - cross.transpose();
  }
  ComponentTests t;
  t.rows = rr.rows;
  double best = 0.0;
  for (int a = 0; a < rr.rows; ++a) {
    const double red = std::clamp(1.0 - q(a, a), 0.0, 1.0);
    t.redundancy[a] = red, t.sqrt_redundancy[a] = std::sqrt(red);
    const double w = red > 1e-12 ? rr.r[a] / t.sqrt_redundancy[a] : 0.0;
    if (std::abs(w) >= std::abs(best)) best = w;
  }
  out->w = best;
  Reliability(t, o, delta0, &out->mdb_arcsec, &out->mdb_range, &out->bnr, &out->redundancy);
}

// The w-tests of target j's readings in the fit.
template <int N>
void TestReadings(const SchurProblem& p, const std::vector<TrackerFrame>& frames,
                  const std::vector<TargetBlock>& targets, int j, const TargetAndTrackers& cov,
                  NetworkResult* result) {
  for (int i : p.layout->of_target[j]) {
    const int k = p.network->observations[i].tracker;
    ReadingRows rr;
    LineariseReading(frames[k], p.reading(i), targets[j].position, &rr, true);
    rr.PadToThreeRows();
    TestReading<N>(rr, k, cov, p.reading(i), result->w_test.delta0, &result->readings[i]);
  }
}

// Target j's covariance from its rows' product I + Y C Y^T: L^-T (I + Y C Y^T) L^-1 (C the
// trackers' a priori covariance), scaled by f; a known target's prior w-test.
void TargetCovariance(const SchurProblem& p, const SchurSystem& sys, const Eigen::Matrix3d& inner,
                      double f, int j, NetworkTargetResult* r) {
  const NetworkTarget& t = p.network->targets[j];
  const Eigen::Matrix3d l_inv =
      sys.l[j].triangularView<Eigen::Lower>().solve(Eigen::Matrix3d(Eigen::Matrix3d::Identity()));
  const Eigen::Matrix3d cpp = l_inv.transpose() * inner * l_inv;  // a priori
  r->covariance = f * cpp;
  if (!PriorInFit(*p.layout, t, j)) return;
  // The prior's w-test: e / sqrt(r), r = 1 - C_kk / sigma_k^2 (a priori).
  const Eigen::Vector3d sigma = t.SigmaInSite();
  double best = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double red = 1.0 - cpp(a, a) / (sigma[a] * sigma[a]);
    const double w = red > 1e-12 ? r->shift[a] / sigma[a] / std::sqrt(red) : 0.0;
    if (std::abs(w) >= std::abs(best)) best = w, r->redundancy = red;
  }
  r->w = best;
}

// What the covariance phase computes of targets [begin, end), 64 at a time: their rows Y
// stacked, times C in one product, each target's I + Y C Y^T from its own rows; with `frames`
// (the tests asked), its readings' w-tests. N: the trackers' block size.
template <int N>
void TargetCovariances(const SchurProblem& p, const SchurSystem& sys, const Eigen::MatrixXd& c,
                       double f, const std::vector<TrackerFrame>* frames,
                       const std::vector<TargetBlock>& targets, int begin, int end,
                       NetworkResult* result) {
  constexpr int kBatch = 64;
  Eigen::MatrixXd rows(3 * kBatch, c.rows()), rows_c;
  TargetAndTrackers cov;
  cov.c = &c;
  for (int j0 = begin; j0 < end; j0 += kBatch) {
    const int m = std::min(kBatch, end - j0);
    rows.setZero();
    for (int a = 0; a < m; ++a)
      if (IsFreeTarget(p.network->targets[j0 + a]))
        for (int i : p.layout->of_target[j0 + a])
          rows.block<3, N>(3 * a, N * p.network->observations[i].tracker) += sys.Y<N>(i);
    rows_c.noalias() = rows.topRows(3 * m) * c;
    for (int a = 0; a < m; ++a) {
      const int j = j0 + a;
      cov.l = nullptr;
      if (IsFreeTarget(p.network->targets[j])) {
        cov.yc = rows_c.middleRows<3>(3 * a);
        cov.inner = Eigen::Matrix3d::Identity() + cov.yc * rows.middleRows<3>(3 * a).transpose();
        cov.l = &sys.l[j];
        TargetCovariance(p, sys, cov.inner, f, j, &result->targets[j]);
      }
      if (frames != nullptr) TestReadings<N>(p, *frames, targets, j, cov, result);
    }
  }
}

// The index in the solver's blocks of n (SchurSystem) of each tracker's parameters in
// NumTrackerParameters() order: its 7, then its terms.
std::vector<int> TrackerParameterIndices(const Network& network, int n) {
  const TrackerBlock block = TrackerBlockOf(network);
  std::vector<int> index;
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    for (int a = 0; a < kNumParameters; ++a) index.push_back(n * static_cast<int>(k) + a);
    for (int t : TrackerTermIds(network.trackers[k]))
      index.push_back(n * static_cast<int>(k) + block.column[t]);
  }
  return index;
}

// Each tracker's calibration (with its terms) and covariance, and the trackers' joint one, from
// the solver's a priori covariance c (blocks of n) scaled by f.
void TrackerResults(const Network& network, const std::vector<Theta>& theta,
                    const Eigen::MatrixXd& c, int n, double f, NetworkResult* result) {
  const std::vector<int> index = TrackerParameterIndices(network, n);
  const int size = static_cast<int>(index.size());
  result->tracker_covariance.resize(size, size);
  for (int a = 0; a < size; ++a)
    for (int b = 0; b < size; ++b) result->tracker_covariance(a, b) = f * c(index[a], index[b]);
  result->trackers.resize(theta.size());
  for (size_t k = 0; k < theta.size(); ++k) {
    const NetworkTracker& tracker = network.trackers[k];
    NetworkTrackerResult& r = result->trackers[k];
    const int offset = TrackerParameterOffset(network.trackers, static_cast<int>(k));
    const int m = NumTrackerParameters(tracker);
    r.calibration = CalibrationOf(theta[k], tracker.convention);
    r.covariance_with_terms = result->tracker_covariance.block(offset, offset, m, m);
    r.covariance = r.covariance_with_terms.topLeftCorner<7, 7>();
    r.terms.clear();
    int a = kNumParameters;
    for (int t : TrackerTermIds(tracker)) {
      TermEstimate e;
      e.term = t;
      e.value = r.calibration.TermValue(t);
      e.spelling = tracker.terms.Spelling(t);
      e.sigma.value = std::sqrt(std::max(0.0, r.covariance_with_terms(a, a)));
      r.terms.push_back(e);
      ++a;
    }
  }
}

// Throws naming each tracker parameter the network does not determine (block by block, as
// CheckNetworkDetermined()): no information at all, or a variance inflation (S^-1)_aa S_aa =
// 1 / (1 - R^2) beyond 1e8 (R its multiple correlation with the others in the reduced system S,
// marginal over the targets: 1 - R^2 below 1e-8, calibrate's rank tolerance).
void CheckParametersDetermined(const Network& network, const SchurSystem& sys,
                               const Eigen::MatrixXd& c) {
  std::string causes;
  const int n = sys.n;
  const TrackerBlock block = TrackerBlockOf(network);
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    std::string names;
    const auto check = [&](int a, const char* name) {
      const int i = n * static_cast<int>(k) + a;
      const double inflation = c(i, i) * sys.s(i, i);
      if (!(sys.s(i, i) > 0.0) || !(inflation < 1e8)) names += std::string(" ") + name;
    };
    for (int a = 0; a < kNumParameters; ++a) check(a, ParameterName(a));
    for (int t : TrackerTermIds(network.trackers[k])) check(block.column[t], TermName(t));
    if (!names.empty())
      causes += "\n  tracker '" + network.trackers[k].name + "':" + names +
                " (with its other parameters)";
  }
  if (!causes.empty())
    throw Error(SourceLocation{network.source_name, 0, 0},
                "the network does not determine these parameters:" + causes,
                "drop the terms named, or add readings that tell them apart (elevations from "
                "low to high, both faces, ranges of several distances)");
}

// The number of free parameters of the network: its trackers' and its free targets'.
int NumFreeParameters(const Network& network) {
  int n = 0;
  for (const NetworkTracker& t : network.trackers) n += NumTrackerParameters(t);
  for (const NetworkTarget& t : network.targets) n += IsFreeTarget(t) ? 3 : 0;
  return n;
}

}  // namespace

void NetworkCovariance(const Network& network, const NetworkOptions& options,
                       const NetworkLayout& layout, bool tests,
                       const std::vector<PointingObservation>& observations,
                       const std::vector<Theta>& theta, const std::vector<TargetBlock>& targets,
                       SolveMemory* memory, NetworkResult* result) {
  const int num_threads = options.num_threads;
  const SchurProblem p{&network, &layout,     &observations,
                       nullptr,  num_threads, TrackerBlockOf(network)};
  const std::vector<TrackerFrame> frames = FramesOf(network, theta);
  SchurSystem sys;
  if (memory->at_solution) {
    std::swap(sys, memory->system);
  } else {
    sys.y.swap(memory->system.y);
    BuildSchurSystem(p, frames, targets, 0.0, &sys);
  }
  int rows = 0;
  for (size_t j = 0; j < network.targets.size(); ++j)
    rows += PriorInFit(layout, network.targets[j], static_cast<int>(j)) ? 3 : 0;
  for (const std::vector<int>& of_target : layout.of_target)
    for (int i : of_target) rows += NumPointingResiduals(observations[i]);
  const Eigen::MatrixXd c = sys.s.inverse();  // a priori (unscaled)
  CheckParametersDetermined(network, sys, c);
  result->num_residuals = rows;
  result->redundancy = rows - NumFreeParameters(network);
  result->variance_factor = result->redundancy > 0 ? 2.0 * sys.cost / result->redundancy : NAN;
  result->global_test =
      GlobalVarianceTest(result->variance_factor, result->redundancy, options.global_test_alpha);
  const double f = std::isfinite(result->variance_factor) ? result->variance_factor : 1.0;
  TrackerResults(network, theta, c, sys.n, f, result);
  ReadingStatistics(p, result);
  result->targets.resize(targets.size());
  for (size_t j = 0; j < targets.size(); ++j) {
    NetworkTargetResult& r = result->targets[j];
    const NetworkTarget& t = network.targets[j];
    r.position_in_site = targets[j].position;
    r.num_observations = static_cast<int>(layout.of_target[j].size());
    if (t.known) r.shift = targets[j].position - t.surveyed_in_site;
  }
  result->tests_computed = tests;
  ParallelFor(static_cast<int>(targets.size()), num_threads, [&](int begin, int end) {
    const std::vector<TrackerFrame>* with = tests ? &frames : nullptr;
    WithBlockSize(sys.n, [&](auto size) {
      TargetCovariances<decltype(size)::value>(p, sys, c, f, with, targets, begin, end, result);
    });
  });
}

}  // namespace internal
}  // namespace eocal
