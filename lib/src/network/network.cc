// The network adjustment (network.h): what determines the network, the initial values (each
// tracker from its known targets, each unknown target by intersection), the solve (eocal's own,
// network_schur.cc, or the Ceres baseline, network_solve.cc) and the covariance marginal over
// the targets.
#include "eocal/network.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "eocal/angles.h"
#include "eocal/refine.h"
#include "estimation/refine_messages.h"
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

Calibration CalibrationOf(const TrackerTheta& theta, AzimuthConvention convention) {
  Calibration c = Calibration::FromParameters({theta[0], theta[1], theta[2]}, theta.segment<3>(3),
                                              theta[6], convention);
  for (int t = 0; t < kNumTerms; ++t) c.SetTermValue(t, theta[kNumParameters + t]);
  return c;
}

TrackerTheta ThetaOf(const Calibration& calibration) {
  TrackerTheta theta;
  theta.head<kNumParameters>() = calibration.ParameterVector();
  for (int t = 0; t < kNumTerms; ++t) theta[kNumParameters + t] = calibration.TermValue(t);
  return theta;
}

TrackerBlock TrackerBlockOf(const Network& network) {
  TrackerBlock block;
  for (int t = 0; t < kNumTerms; ++t)
    for (const NetworkTracker& k : network.trackers)
      if (k.terms.Contains(t)) {
        block.column[t] = block.size++;
        break;
      }
  return block;
}

void SolveNetworkWith(const Network& network, const NetworkOptions& options,
                      const NetworkLayout& layout,
                      const std::vector<PointingObservation>& observations,
                      std::vector<TrackerTheta>* theta, std::vector<TargetBlock>* targets,
                      SolveMemory* memory, NetworkResult* result, double step_tolerance) {
  if (options.solver == NetworkOptions::Solver::kCeres)
    SolveNetwork(network, options, layout, theta, targets, result);
  else
    SolveNetworkSchur(network, options, layout, observations, theta, targets, memory, result,
                      step_tolerance);
}

}  // namespace internal

int NumTrackerParameters(const NetworkTracker& tracker) {
  return kNumParameters + tracker.terms.size();
}

std::vector<int> TrackerTermIds(const NetworkTracker& tracker) {
  std::vector<int> ids;
  for (int t = 0; t < kNumTerms; ++t)
    if (tracker.terms.Contains(t)) ids.push_back(t);
  return ids;
}

int TrackerParameterOffset(const std::vector<NetworkTracker>& trackers, int k) {
  int offset = 0;
  for (int i = 0; i < k; ++i) offset += NumTrackerParameters(trackers[i]);
  return offset;
}

std::vector<std::string> TrackerParameterNames(const std::vector<NetworkTracker>& trackers) {
  std::vector<std::string> names;
  for (const NetworkTracker& t : trackers) {
    for (int p = 0; p < kNumParameters; ++p) names.push_back(t.name + "." + ParameterName(p));
    for (int term : TrackerTermIds(t)) names.push_back(t.name + "." + TermName(term));
  }
  return names;
}

std::string NetworkTermsProblem(const TermSet& terms, AzimuthConvention convention) {
  for (int t : terms) {
    if (IsFirstOrderTerm(t))
      return std::string("the first-order term ") + TermName(t) +
             " is not a term of a network (its rigorous terms are CA NPAE TF TX RC RS)";
    if (t < kNumAxisTerms && convention != AzimuthConvention::kNorthClockwise)
      return std::string("the axis term ") + TermName(t) +
             " is defined for the north_cw convention only";
  }
  return "";
}

namespace {

using internal::TargetBlock;
using Theta = internal::TrackerTheta;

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
// their surveyed positions, with their sigmas, under a robust loss); and per observation, whether
// that refinement found it an outlier.
struct InitialTrackers {
  std::vector<Theta> theta;
  std::vector<char> outlier;
};

// Tracker k's refinement of its known targets (`set`) under a robust loss, with its terms when
// they determine them; else, for a tracker with terms, without them (its terms from 0), whatever
// its residuals (the terms it lacks show in them): *flags false, its outlier verdicts are not
// to be taken then.
RefineResult InitialRefinement(const Network& network, const NetworkOptions& options,
                               const ObservationSet& set, size_t k, bool* flags) {
  const NetworkTracker& tracker = network.trackers[k];
  RefineOptions refine;
  refine.loss = options.loss == LossType::kNone ? LossType::kCauchy : options.loss;
  refine.sigma_arcsec = tracker.sigma_arcsec;
  refine.sigma_range = tracker.sigma_range;
  refine.compute_covariance = false;
  refine.num_threads = options.num_threads;
  refine.terms = tracker.terms;
  RefineResult result;
  RefineSummary summary;
  Refine(refine, set, &result, &summary);
  std::vector<std::string> reasons = summary.UnusableReasons();
  *flags = true;
  if (!reasons.empty() && !tracker.terms.empty()) {
    refine.terms.clear();
    result = RefineResult();
    summary = RefineSummary();
    Refine(refine, set, &result, &summary);
    *flags = false;
    reasons.clear();
    if (!summary.converged || !summary.IsFullyDetermined()) reasons = summary.UnusableReasons();
  }
  if (!reasons.empty())
    throw Error(network.source_name + ": tracker '" + tracker.name +
                    "': no initial calibration from its known targets: " + reasons.front(),
                "give it at least 3 well-spread known targets, and a priori sigmas that are "
                "the readings'");
  return result;
}

InitialTrackers RefineEachTracker(const Network& network, const NetworkOptions& options) {
  InitialTrackers out;
  out.outlier.assign(network.observations.size(), 0);
  std::vector<std::vector<int>> index(network.trackers.size());  // set row -> observation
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
    index[o.tracker].push_back(static_cast<int>(&o - network.observations.data()));
  }
  for (size_t k = 0; k < sets.size(); ++k) {
    bool flags = true;
    const RefineResult result = InitialRefinement(network, options, sets[k], k, &flags);
    out.theta.push_back(internal::ThetaOf(result.calibration));
    for (size_t i = 0; i < result.residuals.size() && flags; ++i)
      out.outlier[index[k][i]] = result.residuals[i].outlier;
  }
  return out;
}

// A known target's first position: its surveyed one; or, when every one of its (two or more)
// readings is an outlier of the trackers' initial refinements and together they agree on a
// point (its intersection, within 3 sigmas RMS), that point: the survey is then the suspect,
// and a robust solve started at the survey would keep the readings out instead (a robust
// loss has minima on both sides).
Eigen::Vector3d InitialKnownTarget(const Network& network,
                                   const std::vector<Calibration>& calibrations,
                                   const std::vector<int>& observations,
                                   const std::vector<char>& outlier, int j) {
  const NetworkTarget& target = network.targets[j];
  int flagged = 0;
  std::vector<NetworkReading> readings;
  for (int i : observations) {
    const NetworkObservation& o = network.observations[i];
    if (o.weight == 0.0) continue;
    flagged += outlier[i];
    readings.push_back({o.tracker, o.gimbal_az_deg, o.gimbal_el_deg, o.gimbal_range, o.face});
  }
  if (!internal::HasPrior(target) || readings.size() < 2 ||
      flagged < static_cast<int>(readings.size()))
    return target.surveyed_in_site;
  NetworkCalibration held;
  held.trackers = network.trackers;
  held.calibrations = calibrations;
  try {
    const Intersection x = IntersectReadings(held, readings);
    if (x.rms_whitened < 3.0) return x.position_in_site;
  } catch (const Error&) {  // not determined by its readings: its survey it is
  }
  return target.surveyed_in_site;
}

// Calibrate's warning for each tracker's term of |t| < 2 (covariance.cc), with its tracker.
void WarnOfInsignificantTerms(const Network& network, NetworkResult* result) {
  for (size_t k = 0; k < result->trackers.size(); ++k)
    for (const TermEstimate& e : result->trackers[k].terms) {
      const std::optional<double> t = e.t_statistic();
      if (t && std::abs(*t) < 2.0)
        result->warnings.push_back("tracker '" + network.trackers[k].name +
                                   "': " + internal::TermNotSignificantWarning(e.name(), *t));
    }
}

}  // namespace

NetworkResult AdjustNetwork(const Network& network, const NetworkOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const internal::NetworkLayout layout = internal::CheckNetworkDetermined(network);
  const InitialTrackers initial = RefineEachTracker(network, options);
  std::vector<Theta> theta = initial.theta;
  const auto t_init = std::chrono::steady_clock::now();
  std::vector<Calibration> calibrations;
  for (size_t k = 0; k < theta.size(); ++k)
    calibrations.push_back(internal::CalibrationOf(theta[k], network.trackers[k].convention));
  std::vector<TargetBlock> targets(network.targets.size());
  for (size_t j = 0; j < targets.size(); ++j) {
    const NetworkTarget& t = network.targets[j];
    targets[j].position = t.known ? InitialKnownTarget(network, calibrations, layout.of_target[j],
                                                       initial.outlier, static_cast<int>(j))
                                  : IntersectRays(network, calibrations, layout.of_target[j]);
  }
  NetworkResult result;
  result.loss = options.loss;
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
  result.w_test = fit.w_test;  // the tests' critical value and delta0
  internal::NetworkCovariance(network, options, fit.layout, internal::TestsFinalFit(options),
                              observations, theta, targets, &memory, &result);
  internal::JudgeReadings(network, options, fit, &result);
  WarnOfInsignificantTerms(network, &result);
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
  // calibrate's rule (RefineSummary::UnusableReasons()): residuals far beyond the a priori sigmas.
  const double sigma0 = std::sqrt(result.variance_factor);
  if (result.redundancy > 0 && sigma0 > RefineSummary::kMaxUsableSigma0) {
    char text[320];
    std::snprintf(text, sizeof(text),
                  "the residuals are %.1f times the a priori sigmas (sigma0; the global test "
                  "rejects by more than a factor %.0f): a missing term, blunders, or sigmas that "
                  "are too small (sigma_arcsec, sigma_range_m)",
                  sigma0, RefineSummary::kMaxUsableSigma0);
    reasons.push_back(text);
  }
  return reasons;
}

}  // namespace eocal
