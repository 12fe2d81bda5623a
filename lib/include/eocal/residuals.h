// Residuals of a calibration against observations, in the local frame: reference angles minus
// the angles of the modelled target (conventions.md, "residuals").
#ifndef EOCAL_RESIDUALS_H_
#define EOCAL_RESIDUALS_H_

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/observations.h"

namespace eocal {

// The residual of one observation. The residuals of a set are in the order of its observations
// (residual i is that of observation i: its id is the set's id(i), or in a calibration record
// CalibrationRecord::residual_id(i)).
struct ObservationResidual {
  double az_deg = 0.0;  // wrapped reference minus model azimuth, (-180, 180]
  double el_deg = 0.0;  // reference minus model elevation
  double range = 0.0;   // gimbal range minus modelled range (0 when not measured)
  bool outlier = false;
  bool masked = false;    // weight 0: left out of the fit (and of the statistics)
  bool rejected = false;  // removed from the fit by data snooping (its w beyond the critical value)
  // (The flags together: 72 bytes a residual, a million of them 69 MiB.)
  // Baarda's w-test and the reliability of the final least-squares fit (statistics.h; NaN when
  // not computed, e.g. for an observation not in the fit):
  double w = std::numeric_limits<double>::quiet_NaN();           // the component of largest |w|
  double redundancy = std::numeric_limits<double>::quiet_NaN();  // smallest of its components
  // Minimal detectable bias at the test's power: of its angles (the larger, arcsec on the sky)
  // and of its laser range (length unit).
  double mdb_arcsec = std::numeric_limits<double>::quiet_NaN();
  double mdb_range = std::numeric_limits<double>::quiet_NaN();
  // External reliability: the largest bias-to-noise ratio of its components, the effect of an
  // undetected bias of one MDB on the parameters in units of their own uncertainty.
  double bnr = std::numeric_limits<double>::quiet_NaN();
};

struct ResidualStatistics {
  // The paper's RMSe1, RMSe2: unweighted RMS of the plain azimuth and elevation differences.
  double rms_az_deg = 0.0;
  double rms_el_deg = 0.0;
  // TPOINT's sky RMS: sqrt(mean(dA^2 cos^2 E + dE^2)), arcseconds.
  double sky_rms_arcsec = 0.0;
  // Mean elevation difference (the paper's mean_T, step 7), degrees.
  double mean_el_deg = 0.0;
};

// The range used for observation `o` when placing the gimbal point p = rho u(a, e + d):
// the laser range when measured; otherwise the range along the gimbal ray that puts the modelled
// target at the reference's distance from the station (so that an exact model has zero residual).
double ModelRange(const Calibration& calibration, const Observation& o);

// The modelled target for an observation: R (rho u(a, e + d) + T) with rho = ModelRange(), or the
// direction R u(a, e + d) when the reference is a direction.
Eigen::Vector3d ModelTargetInLocal(const Calibration& calibration, const Observation& o);

// The residual of one observation; *cos_ref_el receives cos of the reference
// elevation (for the sky RMS).
ObservationResidual ResidualOf(const Calibration& calibration, const Observation& o,
                               double* cos_ref_el);

// Residuals of every observation (outlier = false; masked set for weight 0) and, when
// `statistics` is not null, their statistics over the observations that are not masked and have
// skip_in_statistics[i] false (all of them when null). Runs on up to `num_threads` threads.
std::vector<ObservationResidual> ComputeResiduals(
    const Calibration& calibration, const ObservationSet& set, ResidualStatistics* statistics,
    int num_threads = 1, const std::vector<bool>* skip_in_statistics = nullptr);

// Statistics only (no per-observation output), over the observations that are not masked and
// have skip[i] false (all of them when `skip` is null).
ResidualStatistics ComputeResidualStatistics(const Calibration& calibration,
                                             const ObservationSet& set,
                                             const std::vector<bool>* skip = nullptr,
                                             int num_threads = 1);

}  // namespace eocal

#endif  // EOCAL_RESIDUALS_H_
