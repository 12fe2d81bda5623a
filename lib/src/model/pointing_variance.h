// Internal: the calibration's own uncertainty where it points, for the predictions of
// cross-validation and of the verdict (localization.h's guidance with its covariance).
#ifndef EOCAL_SRC_MODEL_POINTING_VARIANCE_H_
#define EOCAL_SRC_MODEL_POINTING_VARIANCE_H_

#include <cmath>
#include <optional>
#include <utility>

#include "eocal/angles.h"
#include "eocal/localization.h"
#include "eocal/observations.h"

namespace eocal {
namespace internal {

// The covariance without its NaN rows (fixed parameters have no uncertainty), or none when no
// parameter has one (an undetermined fit leaves no prediction).
inline std::optional<ParameterCovariance> FiniteCovariance(const ParameterCovariance& c) {
  if (!c.array().isFinite().any()) return std::nullopt;
  return ParameterCovariance(c.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; }));
}

// The variance of `calibration` (covariance `cov`) in pointing at o's reference, deg^2 on the
// sky: azimuth as dA cos E, elevation; NaN without a covariance.
inline std::pair<double, double> SkyPointingVariance(const Calibration& calibration,
                                                     const std::optional<ParameterCovariance>& cov,
                                                     const Observation& o) {
  const GuidanceCommand g = o.reference_is_direction
                                ? PointAtDirection(calibration, cov, o.target_in_local)
                                : PointAtTarget(calibration, cov, o.target_in_local);
  if (!g.covariance) return {NAN, NAN};
  const double cos_el = std::cos(DegToRad(g.command.el_deg));
  return {(*g.covariance)(0, 0) * cos_el * cos_el, (*g.covariance)(1, 1)};
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_MODEL_POINTING_VARIANCE_H_
