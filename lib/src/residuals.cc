#include "eocal/residuals.h"

#include <cmath>

namespace eocal {

double ModelRange(const Calibration& c, const Observation& o) {
  if (o.has_gimbal_range()) return o.gimbal_range;
  if (o.reference_is_direction) return 1.0;
  // Solve |rho u + T| = |X| for rho > 0: rho = -u.T + sqrt((u.T)^2 - |T|^2 + |X|^2).
  const Eigen::Vector3d u =
      UnitVectorFromAzEl(o.gimbal_az_deg, o.gimbal_el_deg + c.pitch_offset_deg, c.convention);
  const Eigen::Vector3d& t = c.translation_in_gimbal;
  const double ut = u.dot(t);
  const double disc = ut * ut - t.squaredNorm() + o.target_in_local.squaredNorm();
  const double rho = -ut + std::sqrt(std::max(disc, 0.0));
  return rho > 0.0 ? rho : o.target_in_local.norm();
}

Eigen::Vector3d ModelTargetInLocal(const Calibration& c, const Observation& o) {
  if (o.reference_is_direction) return DirectionInLocal(c, o.gimbal_az_deg, o.gimbal_el_deg);
  return TargetInLocal(c, GimbalReading{o.gimbal_az_deg, o.gimbal_el_deg, ModelRange(c, o)});
}

std::vector<ObservationResidual> ComputeResiduals(const Calibration& c, const ObservationSet& set,
                                                  ResidualStatistics* statistics) {
  std::vector<ObservationResidual> out(set.observations.size());
  for (size_t i = 0; i < out.size(); ++i) {
    const Observation& o = set.observations[i];
    const Eigen::Vector3d model = ModelTargetInLocal(c, o);
    const AzEl ref = AzElFromVector(o.target_in_local, c.convention);
    const AzEl mod = AzElFromVector(model, c.convention);
    out[i].id = o.id;
    out[i].az_deg = WrapDeg180(ref.az_deg - mod.az_deg);
    out[i].el_deg = ref.el_deg - mod.el_deg;
    if (o.has_gimbal_range() && !o.reference_is_direction) {
      const Eigen::Vector3d p =
          c.local_from_gimbal.transpose() * o.target_in_local - c.translation_in_gimbal;
      out[i].range = o.gimbal_range - p.norm();
    }
  }
  if (statistics != nullptr) *statistics = SummarizeResiduals(out, set, false);
  return out;
}

ResidualStatistics SummarizeResiduals(const std::vector<ObservationResidual>& residuals,
                                      const ObservationSet& set, bool skip_outliers) {
  ResidualStatistics s;
  double sum_az2 = 0.0, sum_el2 = 0.0, sum_sky2 = 0.0, sum_el = 0.0;
  int n = 0;
  for (size_t i = 0; i < residuals.size(); ++i) {
    const ObservationResidual& r = residuals[i];
    if (skip_outliers && r.outlier) continue;
    const AzEl ref = AzElFromVector(set.observations[i].target_in_local, set.convention);
    const double cos_el = std::cos(DegToRad(ref.el_deg));
    sum_az2 += r.az_deg * r.az_deg;
    sum_el2 += r.el_deg * r.el_deg;
    sum_sky2 += r.az_deg * r.az_deg * cos_el * cos_el + r.el_deg * r.el_deg;
    sum_el += r.el_deg;
    ++n;
  }
  if (n == 0) return s;
  s.rms_az_deg = std::sqrt(sum_az2 / n);
  s.rms_el_deg = std::sqrt(sum_el2 / n);
  s.sky_rms_arcsec = std::sqrt(sum_sky2 / n) * 3600.0;
  s.mean_el_deg = sum_el / n;
  return s;
}

}  // namespace eocal
