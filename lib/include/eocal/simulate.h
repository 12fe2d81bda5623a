// Simulated surveys with a known truth: for planning, testing and Monte Carlo studies.
#ifndef EOCAL_SIMULATE_H_
#define EOCAL_SIMULATE_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/geodetic.h"
#include "eocal/observations.h"

namespace eocal {

struct SimulationOptions {
  int num_targets = 50;
  // Reference targets are spread uniformly over these spans (degrees, length unit).
  double min_az_deg = 0.0, max_az_deg = 360.0;
  double min_el_deg = -2.0, max_el_deg = 45.0;
  double min_range = 300.0, max_range = 5000.0;
  // Noise (one sigma) of the gimbal angle readings (arcsec), the laser ranges (length unit) and
  // the reference positions (length unit, per axis; GPS).
  double angle_noise_arcsec = 5.0;
  // The angle noise is on the sky, as the refinement's sigma_arcsec is: the azimuth reading's
  // noise is angle_noise_arcsec / cos(E) (E the elevation, |cos E| at least 1e-3), so that the
  // residual (dA cos E, dE) has angle_noise_arcsec in both components. false: the same noise on
  // both encoder readings (the sky's azimuth component then has angle_noise_arcsec cos E).
  bool angle_noise_on_sky = true;
  double range_noise = 0.3;
  double position_noise = 0.0;
  // Declare position_noise as each reference position's survey sigma
  // (ObservationSet::reference_sigma, the CSV's ref_sigma_m), for the errors-in-variables fit;
  // false: the noise is unknown to the fit (the survey looks exact).
  bool declare_position_noise = false;
  // Gross outliers: this fraction of observations gets a gimbal reading error of up to
  // outlier_size_deg in azimuth and elevation (uniform in [size/4, size], random sign).
  double outlier_fraction = 0.0;
  double outlier_size_deg = 1.0;
  bool gimbal_ranges = true;     // write laser ranges
  bool reference_ranges = true;  // false: references are directions (at infinity)
  // Observe every other target in face 2 (plunged: az + 180, 180 - el) as well as face 1.
  bool both_faces = false;
  std::uint64_t seed = 1;
  // Called every 65536 targets with the fraction done (may be empty).
  std::function<void(double fraction)> progress;

  bool IsValid(std::string* error) const;
};

// Sets the reference positions' noise given one of the two ways `eocal simulate` and Python take
// it: `hidden` from the fit (--gps_noise_m), or `declared` as each reference's survey sigma
// (--target_sigma_m). Returns false, changing nothing, when both are given (non-zero).
bool SetPositionNoise(double hidden, double declared, SimulationOptions* options);

struct SimulatedSurvey {
  ObservationSet observations;
  Calibration truth;
  std::vector<bool> is_outlier;  // which observations got a gross error
};

// Generates a survey from `truth`: the gimbal readings are the exact guidance commands
// (calibration.h) plus noise and outliers. The same options and seed give the same survey.
SimulatedSurvey Simulate(const SimulationOptions& options, const Calibration& truth);

}  // namespace eocal

#endif  // EOCAL_SIMULATE_H_
