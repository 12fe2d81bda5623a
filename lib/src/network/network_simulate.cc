// A simulated site (network.h): the readings are the exact model's plus noise.
#include <algorithm>
#include <random>

#include "eocal/angles.h"
#include "eocal/network.h"

namespace eocal {
namespace {

// The tracker's exact reading of a site point, plus noise: (az, el - d) of p = R^T x - T.
NetworkObservation Read(const Calibration& truth, const NetworkTracker& tracker,
                        const Eigen::Vector3d& x_site, const SiteSimulationOptions& options,
                        std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d local = tracker.local_from_site * (x_site - tracker.nominal_in_site);
  const Eigen::Vector3d p =
      truth.local_from_gimbal.transpose() * local - truth.translation_in_gimbal;
  const AzEl azel = AzElFromVector(p, tracker.convention);
  GimbalReading exact{azel.az_deg, azel.el_deg - truth.pitch_offset_deg, p.norm()};
  if (HasAnyTerm(truth)) exact = GimbalCommandForTarget(truth, local);  // the rigorous inverse
  const double sigma_deg = options.angle_noise_arcsec / 3600.0;
  NetworkObservation o;
  const double cos_el = std::max(std::cos(azel.el_deg * kRadPerDeg), 1e-3);
  o.gimbal_az_deg = WrapDeg360(exact.az_deg + sigma_deg / cos_el * normal(*rng));
  o.gimbal_el_deg = exact.el_deg + sigma_deg * normal(*rng);
  if (options.ranges) o.gimbal_range = exact.range + options.range_noise * normal(*rng);
  return o;
}

}  // namespace

bool SiteSimulationOptions::IsValid(std::string* error) const {
  const bool ok = num_trackers >= 1 && num_trackers <= 1000 && num_targets >= 1 &&
                  known_fraction >= 0.0 && known_fraction <= 1.0 && target_sigma >= 0.0 &&
                  min_range > 0.0 && min_range <= max_range && min_el_deg >= -90.0 &&
                  min_el_deg <= max_el_deg && max_el_deg <= 90.0 && angle_noise_arcsec > 0.0 &&
                  range_noise > 0.0 && outlier_fraction >= 0.0 && outlier_fraction <= 1.0 &&
                  outlier_size_deg > 0.0 && outlier_size_deg <= 90.0 && sightings >= 1 &&
                  sightings <= 100 && TermsValid();
  if (!ok && error != nullptr)
    *error =
        "invalid site options: trackers in [1, 1000], targets >= 1, known fraction in [0, 1], "
        "target sigma >= 0, 0 < min range <= max range, -90 <= min el <= max el <= 90, "
        "noises > 0, outlier fraction in [0, 1], outlier size in (0, 90] deg, sightings in [1, "
        "100], terms CA NPAE TF TX RC RS each once with a plausible value";
  return ok;
}

bool SiteSimulationOptions::TermsValid() const {
  std::vector<int> seen;
  for (const auto& [term, value] : terms) {
    if (term < 0 || term >= kNumTerms || !IsPlausibleValue(InfoOfTerm(term), value) ||
        std::find(seen.begin(), seen.end(), term) != seen.end())
      return false;
    seen.push_back(term);
  }
  return true;
}

SimulatedSite SimulateSite(const SiteSimulationOptions& options) {
  SimulatedSite site;
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  Network& network = site.network;
  network.source_name = "simulated site (seed " + std::to_string(options.seed) + ")";
  for (int k = 0; k < options.num_trackers; ++k) {
    NetworkTracker t;
    t.name = "T" + std::to_string(k + 1);
    // On the circle; one tracker at the origin (one survey's local frame).
    const double a = 2 * kPi * k / std::max(1, options.num_trackers);
    if (options.num_trackers > 1)
      t.nominal_in_site = options.tracker_radius * Eigen::Vector3d(std::sin(a), std::cos(a), 0.0);
    t.sigma_arcsec = options.angle_noise_arcsec;
    t.sigma_range = options.range_noise;
    Calibration truth = Calibration::FromParameters(
        {0.3 * (unit(rng) - 0.5), 0.3 * (unit(rng) - 0.5), 360.0 * unit(rng)},
        Eigen::Vector3d(0.4 * (unit(rng) - 0.5), 0.4 * (unit(rng) - 0.5), 0.4 * unit(rng)),
        0.2 * (unit(rng) - 0.5), t.convention);
    for (const auto& [term, value] : options.terms) {
      t.terms.Set(term);
      truth.SetTermValue(term, value);
    }
    network.trackers.push_back(t);
    site.truth.push_back(truth);
  }
  const int known = static_cast<int>(std::lround(options.known_fraction * options.num_targets));
  for (int j = 0; j < options.num_targets; ++j) {
    const double az = 360.0 * unit(rng);
    const double el = options.min_el_deg + (options.max_el_deg - options.min_el_deg) * unit(rng);
    const double range = options.min_range + (options.max_range - options.min_range) * unit(rng);
    const Eigen::Vector3d x =
        range * UnitVectorFromAzEl(az, el, AzimuthConvention::kNorthClockwise);
    NetworkTarget t;
    t.id = (j < known ? "K" : "U") + std::to_string(j + 1);
    t.known = j < known;
    if (t.known) {
      t.sigma = options.target_sigma;
      t.surveyed_in_site = x + t.sigma * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    }
    network.targets.push_back(t);
    site.true_targets.push_back(x);
  }
  std::mt19937_64 gross_rng(options.seed ^ 0x6f75746c69657273ull);  // "outliers"
  for (int k = 0; k < options.num_trackers; ++k) {
    for (int j = 0; j < options.num_targets * options.sightings; ++j) {
      NetworkObservation o = Read(site.truth[k], network.trackers[k],
                                  site.true_targets[j / options.sightings], options, &rng);
      o.tracker = k;
      o.target = j / options.sightings;
      const bool outlier =
          options.outlier_fraction > 0.0 && unit(gross_rng) < options.outlier_fraction;
      if (outlier) {
        auto gross = [&]() {
          const double size = options.outlier_size_deg * (0.25 + 0.75 * unit(gross_rng));
          return unit(gross_rng) < 0.5 ? -size : size;
        };
        o.gimbal_az_deg = WrapDeg360(o.gimbal_az_deg + gross());
        o.gimbal_el_deg = std::clamp(o.gimbal_el_deg + gross(), -90.0, 90.0);
      }
      network.observations.push_back(o);
      site.is_outlier.push_back(outlier);
    }
  }
  return site;
}

}  // namespace eocal
