// A tracker of a network as one calibration (network.h): its observations with the adjusted
// targets as references, and its record in the calibrate schema, with the network's solve and
// tests as the refinement's account.
#include <algorithm>
#include <cmath>

#include "calibrate/verdict.h"
#include "eocal/network.h"
#include "eocal/residuals.h"
#include "network/network_internal.h"

namespace eocal {
namespace {

// Tracker k's residuals, as calibrate's (residuals.h: reference minus model, the azimuth not on
// the sky), with the network's verdict and tests; their ids; and the paper's RMS of the plain
// azimuth and elevation differences over the readings in the fit (the residuals kept with
// `keep`).
void TrackerResiduals(const Network& network, const NetworkResult& result, int k,
                      const ObservationSet& set, bool keep, CalibrationRecord* record) {
  const Calibration& calibration = result.trackers[k].calibration;
  double sum_az = 0.0, sum_el = 0.0;
  int count = 0, j = 0;
  for (size_t i = 0; i < network.observations.size(); ++i) {
    if (network.observations[i].tracker != k) continue;
    double cos_el = 1.0;
    ObservationResidual r = ResidualOf(calibration, set.observations[j], &cos_el);
    const NetworkReadingResidual& n = result.readings[i];
    r.outlier = n.outlier;
    r.masked = n.masked;
    r.w = n.w;
    r.redundancy = n.redundancy;
    r.mdb_arcsec = n.mdb_arcsec;
    r.mdb_range = n.mdb_range;
    r.bnr = n.bnr;
    if (n.in_fit && !n.masked) {
      sum_az += r.az_deg * r.az_deg;
      sum_el += r.el_deg * r.el_deg;
      ++count;
    }
    if (keep) {
      record->residuals.push_back(r);
      record->residual_ids.push_back(set.id(j));
    }
    ++j;
  }
  record->rms_az_deg = count > 0 ? std::sqrt(sum_az / count) : 0.0;
  record->rms_el_deg = count > 0 ? std::sqrt(sum_el / count) : 0.0;
}

// The network's solve and tests as the refinement's summary of tracker k: the counts are the
// tracker's, the solve, the variance factor and the tests the network's.
RefineSummary TrackerSummary(const Network& network, const NetworkResult& result, int k) {
  RefineSummary s;
  s.termination = result.termination;
  s.converged = result.converged;
  s.num_observations = result.trackers[k].num_observations;
  s.num_residuals = result.num_residuals;
  s.redundancy = result.redundancy;
  s.variance_factor = result.variance_factor;
  s.global_test = result.global_test;
  s.num_iterations = result.num_iterations;
  s.initial_cost = result.initial_cost;
  s.final_cost = result.final_cost;
  s.seconds = result.seconds;
  s.phase_seconds = {{"initial", result.initial_seconds},
                     {"solve", result.solve_seconds},
                     {"covariance", result.covariance_seconds}};
  s.w_tested = result.tests_computed;
  s.w_test = result.w_test;
  s.outlier_threshold = result.w_test.critical_value;
  s.robust_scale = std::isfinite(result.robust_scale) ? result.robust_scale : 1.0;
  s.min_redundancy = s.max_mdb_arcsec = s.max_bnr = NAN;
  s.max_parameter_effect.fill(NAN);
  s.population_sd_arcsec = NAN;
  for (size_t i = 0; i < network.observations.size(); ++i) {
    if (network.observations[i].tracker != k) continue;
    const NetworkReadingResidual& r = result.readings[i];
    s.num_masked += r.masked;
    s.num_outliers += r.outlier;
    s.num_outliers_kept += r.outlier && r.in_fit;
    if (std::abs(r.w) > result.w_test.critical_value) ++s.num_beyond_critical;
    // The extremes over the tested readings (NaN: none tested); fmin and fmax skip a NaN.
    s.min_redundancy = std::fmin(s.min_redundancy, r.redundancy);
    s.max_mdb_arcsec = std::fmax(s.max_mdb_arcsec, r.mdb_arcsec);
    s.max_bnr = std::fmax(s.max_bnr, r.bnr);
  }
  s.residuals_look_non_normal = result.residuals_look_non_normal;
  s.warnings = result.warnings;
  // AdjustNetwork() solves determined networks.
  s.rank = s.num_free_parameters = NumTrackerParameters(network.trackers[k]);
  s.length_unit = network.length_unit;
  s.initial_guess = "the refinement of the tracker's known targets at their surveyed positions";
  return s;
}

RefinementRecord TrackerRefinement(const Network& network, const NetworkResult& result, int k) {
  RefinementRecord r;
  r.loss = LossTypeName(result.loss);
  r.sigma_arcsec = network.trackers[k].sigma_arcsec;
  r.sigma_range = network.trackers[k].sigma_range;
  r.summary = TrackerSummary(network, result, k);
  const ParameterMatrix& c = result.trackers[k].covariance;
  for (int a = 0; a < kNumParameters; ++a)
    for (int b = 0; b < kNumParameters; ++b) {
      const double den = std::sqrt(c(a, a) * c(b, b));
      r.correlation(a, b) = den > 0.0 ? c(a, b) / den : (a == b ? 1.0 : 0.0);
    }
  for (int a = 0; a < kNumParameters; ++a)
    for (int b = a + 1; b < kNumParameters; ++b)
      if (std::abs(r.correlation(a, b)) > 0.9)
        r.summary.strong_correlations.push_back({a, b, r.correlation(a, b)});
  return r;
}

}  // namespace

ObservationSet TrackerObservations(const Network& network, const NetworkResult& result, int k) {
  const NetworkTracker& tracker = network.trackers[k];
  ObservationSet set;
  set.convention = tracker.convention;
  set.source_name = network.source_name;
  set.length_unit = network.length_unit;
  for (const NetworkObservation& o : network.observations) {
    if (o.tracker != k) continue;
    Observation reading;
    reading.gimbal_az_deg = o.gimbal_az_deg;
    reading.gimbal_el_deg = o.gimbal_el_deg;
    reading.gimbal_range = o.gimbal_range;
    reading.weight = o.weight;
    reading.face = static_cast<std::int16_t>(o.face);
    reading.source_line = o.source_line;
    reading.target_in_local =
        internal::PointInLocal(tracker, result.targets[o.target].position_in_site);
    set.Add(reading, network.targets[o.target].id);
  }
  return set;
}

CalibrationRecord TrackerRecord(const Network& network, const NetworkResult& result, int k,
                                bool include_residuals) {
  const NetworkTrackerResult& t = result.trackers[k];
  CalibrationRecord record;
  record.method = "network";
  record.calibration = t.calibration;
  record.length_unit = network.length_unit;
  record.unusable_reasons = NetworkUnusableReasons(result);
  record.usable = record.unusable_reasons.empty();
  record.num_observations = t.num_observations;
  record.sky_rms_arcsec = t.sky_rms_arcsec;
  record.has_sigma = true;
  for (int p = 0; p < kNumParameters; ++p) record.sigma[p].value = std::sqrt(t.covariance(p, p));
  record.covariance = t.covariance;
  record.terms = t.terms;
  if (!t.terms.empty()) {
    record.full_covariance = t.covariance_with_terms;
    for (int p = 0; p < kNumParameters; ++p)
      record.full_covariance_names.push_back(ParameterName(p));
    for (const TermEstimate& e : t.terms) record.full_covariance_names.push_back(e.name());
  }
  record.refinement = TrackerRefinement(network, result, k);
  const ObservationSet set = TrackerObservations(network, result, k);
  TrackerResiduals(network, result, k, set, include_residuals, &record);
  internal::PredictPointingError(set, &record);
  return record;
}

}  // namespace eocal
