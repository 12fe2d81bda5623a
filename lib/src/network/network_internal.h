// Internal: the phases of the network adjustment (network.h), each in its file: what determines
// the network (network_layout.cc), the solve and the covariance (network_solve.cc).
#ifndef EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_
#define EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "eocal/angles.h"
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

// The cost of a reading (ReadingCost<3> with a measured range, else <2>) of tracker
// `tracker` (its nominal position and convention) whitened by `o`.
ceres::CostFunction* MakeReadingCost(const NetworkTracker& tracker, const PointingObservation& o);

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

// A first position of the point `readings` see: the mean of the located points when some have a
// range, else the least-squares intersection of the rays, sum (I - u u^T)(X - o) = 0.
Eigen::Vector3d InitialPoint(const std::vector<NetworkTracker>& trackers,
                             const std::vector<Calibration>& calibrations,
                             const std::vector<NetworkReading>& readings);

// Solves from the initial values in place; fills the solve's fields of *result.
void SolveNetwork(const Network& network, const NetworkOptions& options,
                  std::vector<Eigen::Matrix<double, 7, 1>>* theta,
                  std::vector<TargetBlock>* targets, NetworkResult* result);

// The trackers' and targets' results at the solution, with the covariance marginal over the
// targets (the Schur complement of the normal matrix), the variance factor, the global test
// and the priors' w-tests. `buffer`: memory for the readings' blocks (SolveNetworkSchur()'s).
void NetworkCovariance(const Network& network, const NetworkLayout& layout,
                       const std::vector<PointingObservation>& observations,
                       const std::vector<Eigen::Matrix<double, 7, 1>>& theta,
                       const std::vector<TargetBlock>& targets, int num_threads,
                       std::vector<Eigen::Matrix<double, 3, 7>>* buffer, NetworkResult* result);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_NETWORK_NETWORK_INTERNAL_H_
