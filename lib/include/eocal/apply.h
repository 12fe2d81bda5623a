// What a calibration is for: localisation (gimbal reading + laser range -> target position) and
// guidance (target position -> gimbal command), with the uncertainty propagated from the
// calibration's covariance.
#ifndef EOCAL_APPLY_H_
#define EOCAL_APPLY_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "eocal/calibration.h"
#include "eocal/calibration_json.h"
#include "eocal/geodetic.h"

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

// Guidance: the exact inverse (eq. 7).
GuidanceCommand PointAtTarget(const Calibration& calibration,
                              const std::optional<ParameterCovariance>& parameter_covariance,
                              const Eigen::Vector3d& target_in_local);

enum class ApplyMode { kAuto, kLocate, kPoint };

struct ApplyOptions {
  // kAuto: kLocate when the input has gimbal_az_deg, else kPoint.
  ApplyMode mode = ApplyMode::kAuto;
  // The station, for WGS84 output of localisation and WGS84 targets of guidance.
  std::optional<GeodeticPosition> station;
};

struct ApplySummary {
  ApplyMode mode = ApplyMode::kAuto;  // the mode used
  int num_rows = 0;
  bool has_uncertainty = false;
};

// Applies `calibration` to a CSV (docs/formats.md, "eocal apply"):
//   locate: id, gimbal_az_deg, gimbal_el_deg, gimbal_range_m -> id, east_m, north_m, up_m,
//           [lat_deg, lon_deg, h_m], sigma_east_m, sigma_north_m, sigma_up_m
//   point:  id and target_east_m, target_north_m, target_up_m | target_lat_deg, target_lon_deg,
//           target_h_m (with the station) | ref_az_deg, ref_el_deg, ref_range_m |
//           ref_lat_deg, ref_lon_deg, ref_h_m
//           -> id, gimbal_az_deg, gimbal_el_deg, gimbal_range_m, sigma_az_arcsec,
//              sigma_el_arcsec, sigma_range_m
// Returns the output CSV text. Throws eocal::Error with file:line:column for bad input.
std::string ApplyCalibrationToCsv(const CalibrationRecord& calibration, std::string_view input,
                                  const std::string& source_name, const ApplyOptions& options,
                                  ApplySummary* summary = nullptr);

}  // namespace eocal

#endif  // EOCAL_APPLY_H_
