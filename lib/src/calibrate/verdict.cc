#include "calibrate/verdict.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "eocal/residuals.h"
#include "model/pointing_variance.h"

namespace eocal {
namespace internal {
namespace {

// 1.4826 x the median |sky residual component| (arcsec) over at most 20000 observations taken
// evenly (a verdict needs no million medians), masked ones left out.
double RobustSkyScaleArcsec(const Calibration& calibration, const ObservationSet& set) {
  const int n = set.size();
  const int stride = std::max(1, n / 20000);
  std::vector<double> components;
  for (int i = 0; i < n; i += stride) {
    const Observation& o = set.observations[i];
    if (o.masked()) continue;
    double cos_el = 1.0;
    const ObservationResidual r = ResidualOf(calibration, o, &cos_el);
    components.push_back(std::abs(r.az_deg * cos_el) * 3600.0);
    components.push_back(std::abs(r.el_deg) * 3600.0);
  }
  if (components.empty()) return NAN;
  auto mid = components.begin() + components.size() / 2;
  std::nth_element(components.begin(), mid, components.end());
  return 1.4826 * *mid;
}

std::string BlunderPulledReason(const CalibrationRecord& record, const ObservationSet& set) {
  const double scale = RobustSkyScaleArcsec(record.calibration, set);
  const double ratio = record.sky_rms_arcsec / (std::sqrt(2.0) * scale);
  if (!(scale > 0.0) || !(ratio > kMaxRmsOverRobustScale)) return "";
  char text[320];
  std::snprintf(text, sizeof(text),
                "blunder-pulled: the sky RMS (%.4g arcsec) is %.0f times what the bulk of the "
                "residuals give (%.4g arcsec): a least-squares fit through blunders; use "
                "--method=ceres (the robust refinement)",
                record.sky_rms_arcsec, ratio, std::sqrt(2.0) * scale);
  return text;
}

}  // namespace

std::vector<std::string> UnusableReasons(const CalibrationRecord& record,
                                         const ObservationSet& set) {
  if (record.refinement) return record.refinement->summary.UnusableReasons();
  std::vector<std::string> reasons;
  if (record.paper_flow && record.paper_flow->diverged)
    reasons.push_back("diverged: " + record.paper_flow->message +
                      "; use --method=ceres (the joint refinement from the closed form)");
  else if (record.paper_flow && !record.paper_flow->converged)
    reasons.push_back("not converged: " + record.paper_flow->message +
                      "; raise --paper_max_iterations or use --method=ceres");
  const std::string pulled = BlunderPulledReason(record, set);
  if (!pulled.empty()) reasons.push_back(pulled);
  return reasons;
}

void PredictPointingError(const ObservationSet& set, CalibrationRecord* record) {
  if (record->cross_validation && record->cross_validation->num_predicted > 0) {
    record->predicted_pointing_arcsec = record->cross_validation->total.rms_arcsec;
    record->predicted_pointing_source = "cross-validation";
    return;
  }
  if (!record->covariance) return;
  const std::optional<ParameterCovariance> cov = FiniteCovariance(*record->covariance);
  if (!cov) return;
  const int n = set.size();
  const int stride = std::max(1, n / 20000);
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i < n; i += stride) {
    const Observation& o = set.observations[i];
    if (o.masked()) continue;
    const auto [var_az, var_el] = SkyPointingVariance(record->calibration, cov, o);
    if (std::isnan(var_az)) continue;
    sum += var_az + var_el;
    ++count;
  }
  if (count == 0) return;
  record->predicted_pointing_arcsec = std::sqrt(sum / count) * 3600.0;
  record->predicted_pointing_source = "covariance";
}

}  // namespace internal
}  // namespace eocal
