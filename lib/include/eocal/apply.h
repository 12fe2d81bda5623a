// `eocal apply`: a calibration applied to a CSV of gimbal readings (localisation) or of targets
// (guidance), with the uncertainty propagated from the calibration's covariance. The geometry is
// in localization.h.
#ifndef EOCAL_APPLY_H_
#define EOCAL_APPLY_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "eocal/calibration.h"
#include "eocal/calibration_record.h"
#include "eocal/geodetic.h"
#include "eocal/localization.h"

namespace eocal {

enum class ApplyMode { kAuto, kLocate, kPoint };

struct ApplyOptions {
  // kAuto: kLocate when the input has gimbal_az_deg, else kPoint.
  ApplyMode mode = ApplyMode::kAuto;
  // The station, for WGS84 output of localisation (with ranges) and WGS84 targets of guidance;
  // given for an input with neither it is an error (it would have no effect).
  std::optional<GeodeticPosition> station;
  // Every azimuth of the input and the output counts from South (S=0, E=90: A = 180 - A_north_cw),
  // as in a TPOINT term list fitted to such a file (north_cw calibrations only).
  bool south_zero_azimuth = false;
};

struct ApplySummary {
  ApplyMode mode = ApplyMode::kAuto;  // the mode used
  int num_rows = 0;
  bool has_uncertainty = false;
};

// Applies `calibration` to a CSV (docs/formats.md, "eocal apply"):
//   locate: id, gimbal_az_deg, gimbal_el_deg, gimbal_range_m -> id, east_m, north_m, up_m,
//           [lat_deg, lon_deg, h_m], sigma_east_m, sigma_north_m, sigma_up_m;
//           without a gimbal_range_m column (targets at infinity, stars):
//           id, gimbal_az_deg, gimbal_el_deg -> id, az_deg, el_deg, sigma_az_arcsec,
//           sigma_el_arcsec (the corrected direction)
//   point:  id and target_east_m, target_north_m, target_up_m | target_lat_deg, target_lon_deg,
//           target_h_m (with the station) | ref_az_deg, ref_el_deg[, ref_range_m] (empty or
//           no range: a direction, the command's range empty) |
//           ref_lat_deg, ref_lon_deg, ref_h_m
//           -> id, gimbal_az_deg, gimbal_el_deg, gimbal_range_m, sigma_az_arcsec,
//              sigma_el_arcsec, sigma_range_m
// Returns the output CSV text. Throws eocal::Error with file:line:column for bad input.
std::string ApplyCalibrationToCsv(const CalibrationRecord& calibration, std::string_view input,
                                  const std::string& source_name, const ApplyOptions& options,
                                  ApplySummary* summary = nullptr);

// The same on the input file `path` ("-": standard input), read up to `max_bytes`.
std::string ApplyCalibrationToCsvFile(const CalibrationRecord& calibration, const std::string& path,
                                      size_t max_bytes, const ApplyOptions& options,
                                      ApplySummary* summary = nullptr);

// A calibration file as `eocal apply --calibration` takes it: a calibration JSON, or a TPOINT-style
// term list (`eocal calibrate --tpoint_output`), told apart by its first character.
struct CalibrationFile {
  CalibrationRecord record;
  // A term list fitted to S=0 azimuths: the input and output azimuths count from South too
  // (ApplyOptions::south_zero_azimuth).
  bool south_zero_azimuth = false;
};
CalibrationFile ReadCalibrationFile(const std::string& path, size_t max_bytes);

}  // namespace eocal

#endif  // EOCAL_APPLY_H_
