// The network adjustment (network.h): what determines the network, the initial values (each
// tracker from its known targets, each unknown target by intersection), the solve (eocal's own,
// network_schur.cc, or the Ceres baseline, network_solve.cc) and the covariance marginal over
// the targets.
#include "eocal/network.h"

#include <chrono>
#include <memory>

#include "eocal/angles.h"
#include "eocal/refine.h"
#include "model/pointing_residual.h"
#include "network/network_internal.h"
#include "network/network_outliers.h"
#include "network/network_schur.h"

namespace eocal {
namespace internal {

Eigen::Vector3d PointInLocal(const NetworkTracker& tracker, const Eigen::Vector3d& site) {
  return tracker.local_from_site * (site - tracker.nominal_in_site);
}

PointingObservation ReadingObservation(const NetworkTracker& tracker, double gimbal_az_deg,
                                       double gimbal_el_deg, double gimbal_range, double weight) {
  Observation reading;
  reading.gimbal_az_deg = gimbal_az_deg;
  reading.gimbal_el_deg = gimbal_el_deg;
  reading.gimbal_range = gimbal_range;
  reading.weight = weight;
  reading.target_in_local = Eigen::Vector3d(1, 0, 0);  // the target is a parameter
  return MakePointingObservation(reading, tracker.sigma_arcsec / kArcsecPerRad, tracker.sigma_range,
                                 true);
}

PointingObservation SolverObservation(const Network& network, const NetworkObservation& o) {
  return ReadingObservation(network.trackers[o.tracker], o.gimbal_az_deg, o.gimbal_el_deg,
                            o.gimbal_range, o.weight);
}

Calibration CalibrationOf(const Eigen::Matrix<double, 7, 1>& theta, AzimuthConvention convention) {
  return Calibration::FromParameters({theta[0], theta[1], theta[2]}, theta.segment<3>(3), theta[6],
                                     convention);
}

void SolveNetworkWith(const Network& network, const NetworkOptions& options,
                      const NetworkLayout& layout,
                      const std::vector<PointingObservation>& observations,
                      std::vector<Eigen::Matrix<double, 7, 1>>* theta,
                      std::vector<TargetBlock>* targets, SolveMemory* memory, NetworkResult* result,
                      double step_tolerance) {
  if (options.solver == NetworkOptions::Solver::kCeres)
    SolveNetwork(network, options, layout, theta, targets, result);
  else
    SolveNetworkSchur(network, options, layout, observations, theta, targets, memory, result,
                      step_tolerance);
}

}  // namespace internal

namespace {

using internal::TargetBlock;
using Theta = Eigen::Matrix<double, 7, 1>;

// An unknown target's first position (internal::InitialPoint()) from its observations, with
// the trackers' initial calibrations.
Eigen::Vector3d IntersectRays(const Network& network, const std::vector<Calibration>& calibrations,
                              const std::vector<int>& observations) {
  std::vector<NetworkReading> readings;
  for (int i : observations) {
    const NetworkObservation& o = network.observations[i];
    readings.push_back({o.tracker, o.gimbal_az_deg, o.gimbal_el_deg, o.gimbal_range, o.face});
  }
  return internal::InitialPoint(network.trackers, calibrations, readings);
}

// Each tracker's initial parameters: the refinement of its observations of known targets (at
// their surveyed positions, with their sigmas).
std::vector<Theta> InitialTrackers(const Network& network, const NetworkOptions& options) {
  std::vector<ObservationSet> sets(network.trackers.size());
  for (size_t k = 0; k < sets.size(); ++k) {
    sets[k].convention = network.trackers[k].convention;
    sets[k].source_name = network.source_name;
  }
  for (const NetworkObservation& o : network.observations) {
    const NetworkTarget& target = network.targets[o.target];
    if (!target.known) continue;
    Observation reading;
    reading.gimbal_az_deg = o.gimbal_az_deg;
    reading.gimbal_el_deg = o.gimbal_el_deg;
    reading.gimbal_range = o.gimbal_range;
    reading.weight = o.weight;
    reading.face = o.face;
    reading.source_line = o.source_line;
    reading.target_in_local =
        internal::PointInLocal(network.trackers[o.tracker], target.surveyed_in_site);
    sets[o.tracker].Add(reading, target.id, target.sigma,
                        target.sigma_vertical > 0.0 ? target.sigma_vertical : NAN);
  }
  std::vector<Theta> theta;
  for (size_t k = 0; k < sets.size(); ++k) {
    RefineOptions refine;
    refine.loss = options.loss == LossType::kNone ? LossType::kCauchy : options.loss;
    refine.sigma_arcsec = network.trackers[k].sigma_arcsec;
    refine.sigma_range = network.trackers[k].sigma_range;
    refine.compute_covariance = false;
    refine.num_threads = options.num_threads;
    RefineResult result;
    RefineSummary summary;
    Refine(refine, sets[k], &result, &summary);
    if (!summary.IsSolutionUsable())
      throw Error(network.source_name + ": tracker '" + network.trackers[k].name +
                      "': no initial calibration from its known targets (" + summary.termination +
                      ")",
                  "give it at least 3 well-spread known targets");
    theta.push_back(result.calibration.ParameterVector());
  }
  return theta;
}

}  // namespace

NetworkResult AdjustNetwork(const Network& network, const NetworkOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const internal::NetworkLayout layout = internal::CheckNetworkDetermined(network);
  std::vector<Theta> theta = InitialTrackers(network, options);
  const auto t_init = std::chrono::steady_clock::now();
  std::vector<Calibration> calibrations;
  for (size_t k = 0; k < theta.size(); ++k)
    calibrations.push_back(internal::CalibrationOf(theta[k], network.trackers[k].convention));
  std::vector<TargetBlock> targets(network.targets.size());
  for (size_t j = 0; j < targets.size(); ++j) {
    const NetworkTarget& t = network.targets[j];
    targets[j].position =
        t.known ? t.surveyed_in_site : IntersectRays(network, calibrations, layout.of_target[j]);
  }
  NetworkResult result;
  const std::vector<PointingObservation> observations =
      internal::SolverObservations(network, options.num_threads);
  internal::SolveMemory memory;  // the solves' system, for the covariance
  internal::SolveNetworkWith(
      network, options, layout, observations, &theta, &targets, &memory, &result,
      internal::RefitsWithoutOutliers(options) ? internal::kClassifyingStepTolerance
                                               : internal::kStepTolerance);
  const internal::NetworkFit fit = internal::RefitWithoutOutliers(
      network, options, layout, observations, &theta, &targets, &memory, &result);
  const auto t_solve = std::chrono::steady_clock::now();
  internal::NetworkCovariance(network, options, fit.layout, internal::TestsFinalFit(options),
                              observations, theta, targets, &memory, &result);
  internal::JudgeReadings(network, options, fit, &result);
  result.initial_seconds = std::chrono::duration<double>(t_init - start).count();
  result.solve_seconds = std::chrono::duration<double>(t_solve - t_init).count();
  result.covariance_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_solve).count();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::vector<std::string> NetworkUnusableReasons(const NetworkResult& result) {
  std::vector<std::string> reasons;
  if (!result.converged)
    reasons.push_back("the network adjustment did not converge: " + result.termination);
  if (result.residuals_look_non_normal)
    reasons.push_back(
        "the network's residuals are far from normal under the loss 'none' (blunders pull it): "
        "use --loss=cauchy");
  return reasons;
}

CalibrationRecord TrackerRecord(const Network& network, const NetworkResult& result, int k) {
  const NetworkTrackerResult& t = result.trackers[k];
  CalibrationRecord record;
  record.method = "network";
  record.calibration = t.calibration;
  record.length_unit = network.length_unit;
  record.unusable_reasons = NetworkUnusableReasons(result);
  record.usable = record.unusable_reasons.empty();
  record.num_observations = t.num_observations;
  record.sky_rms_arcsec = t.sky_rms_arcsec;
  record.has_sigma = true;
  for (int p = 0; p < kNumParameters; ++p) record.sigma[p].value = std::sqrt(t.covariance(p, p));
  record.covariance = t.covariance;
  return record;
}

}  // namespace eocal
