#include "eocal/simulate.h"

#include <cmath>
#include <random>

#include "eocal/angles.h"
#include "eocal/error.h"

namespace eocal {

bool SimulationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    *error = e;
    return false;
  };
  if (num_targets < 1 || num_targets > 100000000) return fail("num_targets must be in [1, 1e8]");
  if (!(min_el_deg >= -90 && max_el_deg <= 90 && min_el_deg <= max_el_deg))
    return fail("elevation span must satisfy -90 <= min <= max <= 90");
  if (!(min_az_deg <= max_az_deg && std::isfinite(min_az_deg) && std::isfinite(max_az_deg)))
    return fail("azimuth span must satisfy min <= max");
  if (!(min_range > 0 && min_range <= max_range && max_range <= limits::kMaxRange))
    return fail("range span must satisfy 0 < min <= max");
  if (!(angle_noise_arcsec >= 0 && range_noise >= 0 && position_noise >= 0 &&
        std::isfinite(angle_noise_arcsec) && std::isfinite(range_noise) &&
        std::isfinite(position_noise)))
    return fail("noise levels must be finite and >= 0");
  if (declare_position_noise && position_noise > 0 && !reference_ranges)
    return fail("a declared position noise needs reference positions, not directions");
  if (!(outlier_fraction >= 0 && outlier_fraction <= 1))
    return fail("outlier_fraction must be in [0, 1]");
  if (!(outlier_size_deg >= 0 && outlier_size_deg <= 90))
    return fail("outlier_size_deg must be in [0, 90]");
  return true;
}

namespace {

// Every parameter and term of the truth finite and plausible (parameters.h bounds).
void CheckTruth(const Calibration& truth) {
  const Eigen::Matrix<double, kNumParameters, 1> v = truth.ParameterVector();
  auto check = [](const ParameterInfo& info, double value, const char* what) {
    if (IsPlausibleValue(info, value)) return;
    throw Error(std::string("invalid truth: ") + what + info.name +
                    " is not a finite, plausible value (|" + info.name +
                    "| <= " + std::to_string(info.max_abs) + " " + info.unit + ")",
                "give finite truth values");
  };
  for (int k = 0; k < kNumParameters; ++k) check(InfoOfParameter(k), v[k], "");
  for (int k = 0; k < kNumTerms; ++k) check(InfoOfTerm(k), truth.TermValue(k), "term ");
  for (int k : truth.first_order.ids) check(InfoOfTerm(k), truth.TermValue(k), "term ");
}

}  // namespace

SimulatedSurvey Simulate(const SimulationOptions& options, const Calibration& truth) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid simulation options: " + error);
  CheckTruth(truth);
  SimulatedSurvey out;
  out.truth = truth;
  out.observations.convention = truth.convention;
  out.observations.source_name = "simulation";
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double noise_deg = options.angle_noise_arcsec / 3600.0;
  const int n = options.num_targets;
  out.observations.observations.reserve(n);
  out.is_outlier.reserve(n);
  for (int i = 0; i < n; ++i) {
    if (options.progress && (i & 0xffff) == 0 && i > 0)
      options.progress(static_cast<double>(i) / n);
    // Stratified in azimuth, uniform in sin(elevation) span and in range.
    const double az =
        options.min_az_deg + (options.max_az_deg - options.min_az_deg) * (i + unit(rng)) / n;
    const double el = options.min_el_deg + (options.max_el_deg - options.min_el_deg) * unit(rng);
    const double range = options.min_range + (options.max_range - options.min_range) * unit(rng);
    const Eigen::Vector3d dir = UnitVectorFromAzEl(az, el, truth.convention);
    const Eigen::Vector3d target = range * dir;
    const int face = options.both_faces && (i % 2 == 1) ? 2 : 1;
    const GimbalReading exact = options.reference_ranges
                                    ? GimbalCommandForTarget(truth, target, face)
                                    : GimbalCommandForDirection(truth, dir, face);
    Observation o;
    // On the sky: the azimuth reading's noise grows as 1 / cos E (eq. of the residual r_az).
    const double az_noise_deg =
        options.angle_noise_on_sky
            ? noise_deg / std::max(std::abs(std::cos(exact.el_deg * kRadPerDeg)), 1e-3)
            : noise_deg;
    o.gimbal_az_deg = exact.az_deg + az_noise_deg * normal(rng);
    o.gimbal_el_deg = exact.el_deg + noise_deg * normal(rng);
    const bool outlier = unit(rng) < options.outlier_fraction;
    if (outlier) {
      auto gross = [&]() {
        const double size = options.outlier_size_deg * (0.25 + 0.75 * unit(rng));
        return unit(rng) < 0.5 ? -size : size;
      };
      o.gimbal_az_deg += gross();
      o.gimbal_el_deg += gross();
    }
    o.gimbal_az_deg = WrapDeg360(o.gimbal_az_deg);
    o.face = face;
    // Keep face-1 elevations inside [-90, 90] (a reading past the zenith folds back).
    if (face == 1 && o.gimbal_el_deg > 90.0) o.gimbal_el_deg = 180.0 - o.gimbal_el_deg;
    if (face == 1 && o.gimbal_el_deg < -90.0) o.gimbal_el_deg = -180.0 - o.gimbal_el_deg;
    if (face == 2 && o.gimbal_el_deg < 90.0) o.gimbal_el_deg = 180.0 - o.gimbal_el_deg;
    if (face == 2 && o.gimbal_el_deg > 270.0) o.gimbal_el_deg = 540.0 - o.gimbal_el_deg;
    if (options.gimbal_ranges && options.reference_ranges)
      o.gimbal_range = std::max(exact.range + options.range_noise * normal(rng), 1e-6);
    if (options.reference_ranges) {
      o.target_in_local =
          target + options.position_noise * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    } else {
      o.target_in_local = dir;
      o.reference_is_direction = true;
    }
    const bool declared = options.declare_position_noise && !o.reference_is_direction;
    out.observations.Add(o, "S" + std::to_string(i + 1), declared ? options.position_noise : 0.0);
    out.is_outlier.push_back(outlier);
  }
  return out;
}

bool SetPositionNoise(double hidden, double declared, SimulationOptions* options) {
  if (hidden != 0.0 && declared != 0.0) return false;
  options->position_noise = declared != 0.0 ? declared : hidden;
  options->declare_position_noise = declared != 0.0;
  return true;
}

}  // namespace eocal
