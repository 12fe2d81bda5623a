// What a calibration is for, as geometry: localisation (gimbal reading + laser range -> target
// position) and guidance (target position -> gimbal command), with the uncertainty propagated
// from the calibration's covariance. apply.h is the CSV front end of `eocal apply`.
#ifndef EOCAL_LOCALIZATION_H_
#define EOCAL_LOCALIZATION_H_

#include <Eigen/Core>
#include <optional>

#include "eocal/calibration.h"

namespace eocal {

using ParameterCovariance = Eigen::Matrix<double, kNumParameters, kNumParameters>;

struct LocatedTarget {
  Eigen::Vector3d target_in_local = Eigen::Vector3d::Zero();  // metres (length unit), ENU
  // Covariance of target_in_local due to the calibration's uncertainty (not the reading noise).
  std::optional<Eigen::Matrix3d> covariance;
};

struct GuidanceCommand {
  GimbalReading command;  // az, el (deg), expected laser range
  // Covariance of (az deg, el deg, range) due to the calibration's uncertainty.
  std::optional<Eigen::Matrix3d> covariance;
};

// Localisation: eq. 2's forward model. `parameter_covariance` (ParameterIndex order and units) is
// propagated to first order when given and finite.
LocatedTarget LocateTarget(const Calibration& calibration,
                           const std::optional<ParameterCovariance>& parameter_covariance,
                           const GimbalReading& reading);

// A target at infinity (a star): the corrected direction of a reading without a range, its
// azimuth in [0, 360) and elevation (deg, the calibration's convention), with the covariance of
// (az, el) in deg^2 due to the calibration's uncertainty.
struct LocatedDirection {
  Eigen::Vector3d direction_in_local = Eigen::Vector3d::UnitZ();
  double az_deg = 0.0, el_deg = 0.0;
  std::optional<Eigen::Matrix2d> covariance;
};
LocatedDirection LocateDirection(const Calibration& calibration,
                                 const std::optional<ParameterCovariance>& parameter_covariance,
                                 double az_deg, double el_deg);

// Guidance at a direction (a target at infinity): the command has range 0.
GuidanceCommand PointAtDirection(const Calibration& calibration,
                                 const std::optional<ParameterCovariance>& parameter_covariance,
                                 const Eigen::Vector3d& direction_in_local);

// Guidance: the exact inverse (eq. 7).
GuidanceCommand PointAtTarget(const Calibration& calibration,
                              const std::optional<ParameterCovariance>& parameter_covariance,
                              const Eigen::Vector3d& target_in_local);

}  // namespace eocal

#endif  // EOCAL_LOCALIZATION_H_
