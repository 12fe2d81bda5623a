// The network's least-squares problem (network.h): one residual block per reading over its
// tracker's 7 parameters and its target's position, one prior block per known target with a
// sigma; the targets in the first elimination group (Schur). Then the normal matrix at the
// solution and its Schur complement for the covariance marginal over the targets.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <memory>

#include "eocal/angles.h"
#include "network/network_internal.h"

namespace eocal {
namespace internal {
namespace {

using Theta = Eigen::Matrix<double, 7, 1>;

struct PriorCost {
  Eigen::Vector3d surveyed;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = (x[k] - surveyed[k]) * inv_sigma;
    return true;
  }
};

ceres::CostFunction* ReadingCostOf(const Network& network, const NetworkObservation& o) {
  return MakeReadingCost(network.trackers[o.tracker], SolverObservation(network, o));
}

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

// Whether target j is a parameter (not a known target held exact).
bool IsFree(const NetworkTarget& t) { return !t.known || t.sigma > 0.0; }

}  // namespace

ceres::CostFunction* MakeReadingCost(const NetworkTracker& tracker, const PointingObservation& p) {
  if (p.has_range)
    return new ceres::AutoDiffCostFunction<ReadingCost<3>, 3, 7, 3>(
        new ReadingCost<3>{p, tracker.nominal_in_site, tracker.convention});
  return new ceres::AutoDiffCostFunction<ReadingCost<2>, 2, 7, 3>(
      new ReadingCost<2>{p, tracker.nominal_in_site, tracker.convention});
}

void SolveNetwork(const Network& network, const NetworkOptions& options, std::vector<Theta>* theta,
                  std::vector<TargetBlock>* targets, NetworkResult* result) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (size_t j = 0; j < targets->size(); ++j) {
    double* x = (*targets)[j].position.data();
    const NetworkTarget& t = network.targets[j];
    problem.AddParameterBlock(x, 3);
    ordering->AddElementToGroup(x, 0);
    if (!IsFree(t)) {
      problem.SetParameterBlockConstant(x);
    } else if (t.known) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(
                                   new PriorCost{t.surveyed_in_site, 1.0 / t.sigma}),
                               nullptr, x);
    }
  }
  for (Theta& th : *theta) {
    problem.AddParameterBlock(th.data(), 7);
    ordering->AddElementToGroup(th.data(), 1);
  }
  for (const NetworkObservation& o : network.observations) {
    if (o.weight == 0.0) continue;
    problem.AddResidualBlock(ReadingCostOf(network, o), MakeLoss(options),
                             (*theta)[o.tracker].data(), (*targets)[o.target].position.data());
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

// The normal matrix's blocks: the trackers' (dense, 7 per tracker), each free target's 3 x 3 and
// its 3 x 7 blocks with the trackers that see it.
struct NormalBlocks {
  Eigen::MatrixXd tt;
  std::vector<Eigen::Matrix3d> pp;
  std::vector<std::vector<std::pair<int, Eigen::Matrix<double, 3, 7>>>> pt;
  double chi2 = 0.0;
  int rows = 0;
  std::vector<double> sum_sq_sky;  // per tracker, radians^2 (unwhitened)
  std::vector<int> count;

  Eigen::Matrix<double, 3, 7>& Pt(int j, int k) {
    for (auto& [tracker, block] : pt[j])
      if (tracker == k) return block;
    pt[j].emplace_back(k, Eigen::Matrix<double, 3, 7>::Zero());
    return pt[j].back().second;
  }
};

NormalBlocks Accumulate(const Network& network, const std::vector<Theta>& theta,
                        const std::vector<TargetBlock>& targets) {
  const int nt = static_cast<int>(theta.size());
  NormalBlocks n;
  n.tt = Eigen::MatrixXd::Zero(7 * nt, 7 * nt);
  n.pp.assign(targets.size(), Eigen::Matrix3d::Zero());
  n.pt.resize(targets.size());
  n.sum_sq_sky.assign(nt, 0.0);
  n.count.assign(nt, 0);
  for (size_t j = 0; j < targets.size(); ++j) {
    const NetworkTarget& t = network.targets[j];
    if (!t.known || !(t.sigma > 0.0)) continue;
    n.pp[j] += Eigen::Matrix3d::Identity() / (t.sigma * t.sigma);
    const Eigen::Vector3d e = (targets[j].position - t.surveyed_in_site) / t.sigma;
    n.chi2 += e.squaredNorm();
    n.rows += 3;
  }
  for (const NetworkObservation& o : network.observations) {
    if (o.weight == 0.0) continue;
    std::unique_ptr<ceres::CostFunction> cost(ReadingCostOf(network, o));
    const int rows = cost->num_residuals();
    double r[3];
    Eigen::Matrix<double, 3, 7, Eigen::RowMajor> jt;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> jx;
    const double* params[2] = {theta[o.tracker].data(), targets[o.target].position.data()};
    double* jac[2] = {jt.data(), jx.data()};
    cost->Evaluate(params, r, jac);
    const int k = o.tracker;
    const auto a = jt.topRows(rows);
    const auto b = jx.topRows(rows);
    n.tt.block<7, 7>(7 * k, 7 * k) += a.transpose() * a;
    if (IsFree(network.targets[o.target])) {
      n.pp[o.target] += b.transpose() * b;
      n.Pt(o.target, k) += b.transpose() * a;
    }
    for (int i = 0; i < rows; ++i) n.chi2 += r[i] * r[i];
    n.rows += rows;
    const double scale = SolverObservation(network, o).angle_scale;
    n.sum_sq_sky[k] += (r[0] * r[0] + r[1] * r[1]) / (scale * scale);
    ++n.count[k];
  }
  return n;
}

}  // namespace

void NetworkCovariance(const Network& network, const std::vector<Theta>& theta,
                       const std::vector<TargetBlock>& targets, NetworkResult* result) {
  NormalBlocks n = Accumulate(network, theta, targets);
  const int nt = static_cast<int>(theta.size());
  // The Schur complement over the free targets: S = N_tt - sum N_tp N_pp^-1 N_pt.
  Eigen::MatrixXd s = n.tt;
  std::vector<Eigen::Matrix3d> pp_inv(targets.size(), Eigen::Matrix3d::Zero());
  int free_targets = 0;
  for (size_t j = 0; j < targets.size(); ++j) {
    if (!IsFree(network.targets[j])) continue;
    ++free_targets;
    pp_inv[j] = n.pp[j].inverse();
    for (const auto& [k1, b1] : n.pt[j])
      for (const auto& [k2, b2] : n.pt[j])
        s.block<7, 7>(7 * k1, 7 * k2) -= b1.transpose() * pp_inv[j] * b2;
  }
  const Eigen::MatrixXd c = s.inverse();  // a priori (unscaled)
  result->num_residuals = n.rows;
  result->redundancy = n.rows - 7 * nt - 3 * free_targets;
  result->variance_factor = result->redundancy > 0 ? n.chi2 / result->redundancy : NAN;
  result->global_test = GlobalVarianceTest(result->variance_factor, result->redundancy, 0.05);
  const double f = std::isfinite(result->variance_factor) ? result->variance_factor : 1.0;
  result->tracker_covariance = f * c;
  result->trackers.resize(nt);
  for (int k = 0; k < nt; ++k) {
    NetworkTrackerResult& t = result->trackers[k];
    t.calibration = CalibrationOf(theta[k], network.trackers[k].convention);
    t.covariance = f * c.block<7, 7>(7 * k, 7 * k);
    t.num_observations = n.count[k];
    t.sky_rms_arcsec =
        n.count[k] > 0 ? std::sqrt(n.sum_sq_sky[k] / n.count[k]) * kArcsecPerRad : 0.0;
  }
  result->targets.resize(targets.size());
  for (size_t j = 0; j < targets.size(); ++j) {
    NetworkTargetResult& r = result->targets[j];
    const NetworkTarget& t = network.targets[j];
    r.position_in_site = targets[j].position;
    if (t.known) r.shift = targets[j].position - t.surveyed_in_site;
    if (!IsFree(t)) continue;
    // C_pp = N_pp^-1 + N_pp^-1 N_pt C_tt N_tp N_pp^-1.
    Eigen::Matrix<double, 3, Eigen::Dynamic> g = Eigen::MatrixXd::Zero(3, 7 * nt);
    for (const auto& [k, b] : n.pt[j]) g.middleCols<7>(7 * k) = pp_inv[j] * b;
    const Eigen::Matrix3d cpp = pp_inv[j] + g * c * g.transpose();
    r.covariance = f * cpp;
    if (t.known) {
      // The prior's w-test: e / sqrt(r), r = 1 - C_kk / sigma^2 (a priori).
      double best = 0.0;
      for (int a = 0; a < 3; ++a) {
        const double red = 1.0 - cpp(a, a) / (t.sigma * t.sigma);
        const double w = red > 1e-12 ? r.shift[a] / t.sigma / std::sqrt(red) : 0.0;
        if (std::abs(w) >= std::abs(best)) best = w, r.redundancy = red;
      }
      r.w = best;
    }
  }
  for (const NetworkObservation& o : network.observations)
    if (o.weight != 0.0) ++result->targets[o.target].num_observations;
}

}  // namespace internal
}  // namespace eocal
