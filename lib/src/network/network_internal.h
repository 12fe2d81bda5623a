// Internal: the phases of the network adjustment (network.h), each in its file: what determines
// the network (network_layout.cc), the solve and the covariance (network_solve.cc).
#ifndef EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_
#define EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_

#include <Eigen/Core>
#include <vector>

#include "eocal/network.h"
#include "model/pointing_residual.h"

namespace eocal {
namespace internal {

// Which observations see each target, and each tracker's observations.
struct NetworkLayout {
  std::vector<std::vector<int>> of_target, of_tracker;
};

// The layout; throws eocal::Error naming every undetermined block (network.h).
NetworkLayout CheckNetworkDetermined(const Network& network);

// A target's parameter block (site frame).
struct TargetBlock {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

// The reading's solver data (whitening by the tracker's sigmas and the weight; the target is
// the parameter, not this observation's).
PointingObservation SolverObservation(const Network& network, const NetworkObservation& o);
Eigen::Vector3d PointInLocal(const NetworkTracker& tracker, const Eigen::Vector3d& site);
Eigen::Matrix<double, 7, 1> ThetaOf(const Calibration& c);
Calibration CalibrationOf(const Eigen::Matrix<double, 7, 1>& theta, AzimuthConvention convention);

// Solves from the initial values in place; fills the solve's fields of *result.
void SolveNetwork(const Network& network, const NetworkOptions& options,
                  std::vector<Eigen::Matrix<double, 7, 1>>* theta,
                  std::vector<TargetBlock>* targets, NetworkResult* result);

// The trackers' and targets' results at the solution, with the covariance marginal over the
// targets (the Schur complement of the normal matrix), the variance factor, the global test
// and the priors' w-tests.
void NetworkCovariance(const Network& network,
                       const std::vector<Eigen::Matrix<double, 7, 1>>& theta,
                       const std::vector<TargetBlock>& targets, NetworkResult* result);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_
