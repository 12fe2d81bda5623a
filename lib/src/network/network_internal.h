// Internal: the phases of the network adjustment (network.h), each in its file: what determines
// the network (network_layout.cc), the solve and the covariance (network_solve.cc).
#ifndef EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_
#define EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "eocal/angles.h"
#include "eocal/network.h"
#include "model/pointing_residual.h"

namespace eocal {
namespace internal {

struct SolveMemory;  // network_schur.h

// A tracker's parameters as the solver holds them: the 7 (ParameterIndex order and units), then
// the 6 rigorous terms at 7 + Term (CA NPAE TF TX arcsec, RC length unit, RS ppm); the terms the
// tracker does not fit stay 0.
constexpr int kMaxTrackerParameters = 7 + kNumTerms;
using TrackerTheta = Eigen::Matrix<double, kMaxTrackerParameters, 1>;
// The solver's block of every tracker in a network: the 7 parameters, then the terms any tracker
// lists, in Term order (a tracker that does not list one holds it at 0): its size, 7 to 13, and
// the column of each term in it (-1: no tracker lists it). A network without terms has blocks of
// 7, and one whose trackers list CA NPAE RC blocks of 10.
struct TrackerBlock {
  int size = kNumParameters;
  int column[kNumTerms] = {-1, -1, -1, -1, -1, -1};
};
TrackerBlock TrackerBlockOf(const Network& network);
inline int TrackerBlockSize(const Network& network) { return TrackerBlockOf(network).size; }

// Which observations see each target, and each tracker's observations; the known targets whose
// survey prior is left out of the fit (the outlier verdict's; empty: none).
struct NetworkLayout {
  std::vector<std::vector<int>> of_target, of_tracker;
  std::vector<char> prior_out;
};

// What is wrong with a reading's values (limits:: of observations.h, for its face): the column it
// is in (null when nothing is), what and the hint. The network's readers and
// CheckNetworkDetermined() check the same.
struct ReadingProblem {
  const char* column = nullptr;
  const char* what = "";
  const char* hint = "";
};
ReadingProblem CheckReadingValues(double gimbal_az_deg, double gimbal_el_deg, double gimbal_range,
                                  double weight, int face = 1);

// The layout; throws eocal::Error naming every undetermined block (network.h).
NetworkLayout CheckNetworkDetermined(const Network& network);

// A target's parameter block (site frame).
struct TargetBlock {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// Whether a target has a survey prior: known, with a sigma (not held exact).
inline bool HasPrior(const NetworkTarget& t) { return t.known && t.sigma > 0.0; }
// Whether a target is a parameter: unknown, or with a prior.
inline bool IsFreeTarget(const NetworkTarget& t) { return !t.known || HasPrior(t); }
// Whether target j's survey prior is in the fit of `layout`: it has one, not left out.
inline bool PriorInFit(const NetworkLayout& layout, const NetworkTarget& t, int j) {
  return HasPrior(t) && (layout.prior_out.empty() || !layout.prior_out[j]);
}
// Whether target j is known in the fit of `layout`: held exact, or with its prior in it.
inline bool KnownInFit(const NetworkLayout& layout, const NetworkTarget& t, int j) {
  return t.known && (t.sigma == 0.0 || PriorInFit(layout, t, j));
}

// A reading's solver data (whitening by the tracker's sigmas and the weight; the target is the
// parameter, not the reading's): of a reading to locate, and of a network's observation.
PointingObservation ReadingObservation(const NetworkTracker& tracker, double gimbal_az_deg,
                                       double gimbal_el_deg, double gimbal_range, double weight);
PointingObservation SolverObservation(const Network& network, const NetworkObservation& o);
Eigen::Vector3d PointInLocal(const NetworkTracker& tracker, const Eigen::Vector3d& site);
Calibration CalibrationOf(const TrackerTheta& theta, AzimuthConvention convention);
TrackerTheta ThetaOf(const Calibration& calibration);

// A first position of the point `readings` see: the mean of the located points when some have a
// range, else the least-squares intersection of the rays, sum (I - u u^T)(X - o) = 0.
Eigen::Vector3d InitialPoint(const std::vector<NetworkTracker>& trackers,
                             const std::vector<Calibration>& calibrations,
                             const std::vector<NetworkReading>& readings);

// Solves from the initial values in place, with the readings of `layout`; fills the solve's
// fields of *result.
void SolveNetwork(const Network& network, const NetworkOptions& options,
                  const NetworkLayout& layout, std::vector<TrackerTheta>* theta,
                  std::vector<TargetBlock>* targets, NetworkResult* result);

// The trackers' and targets' results at the solution of the readings of `layout`, with the
// covariance marginal over the targets (the Schur complement of the normal matrix), the variance
// factor, the global test (at options.global_test_alpha), the priors' w-tests and, with `tests`,
// the readings' (every reading's residual; those of `layout` are in the fit). `memory`: the
// solve's (SolveNetworkSchur()'s: its system when at the solution, else its blocks' memory).
void NetworkCovariance(const Network& network, const NetworkOptions& options,
                       const NetworkLayout& layout, bool tests,
                       const std::vector<PointingObservation>& observations,
                       const std::vector<TrackerTheta>& theta,
                       const std::vector<TargetBlock>& targets, SolveMemory* memory,
                       NetworkResult* result);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_
