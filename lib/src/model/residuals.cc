#include "eocal/residuals.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "base/large_array.h"
#include "base/parallel.h"
#include "base/small_angle.h"
#include "model/axis_frame.h"

namespace eocal {

namespace {

// The range along the gimbal ray u that puts rho u + T at the reference's distance |X|:
// |rho u + T| = |X|, rho = -u.T + sqrt((u.T)^2 - |T|^2 + |X|^2).
double RangeAlongRay(const Calibration& c, const Eigen::Vector3d& u, const Observation& o) {
  if (o.has_gimbal_range()) return c.range_terms.Corrected(o.gimbal_range);
  if (o.reference_is_direction) return 1.0;
  const Eigen::Vector3d& t = c.translation_in_gimbal;
  const double ut = u.dot(t);
  const double disc = ut * ut - t.squaredNorm() + o.target_in_local.squaredNorm();
  const double rho = -ut + std::sqrt(std::max(disc, 0.0));
  return rho > 0.0 ? rho : o.target_in_local.norm();
}

}  // namespace

double ModelRange(const Calibration& c, const Observation& o) {
  return RangeAlongRay(
      c, UnitVectorFromAzEl(o.gimbal_az_deg, o.gimbal_el_deg + c.pitch_offset_deg, c.convention),
      o);
}

Eigen::Vector3d ModelTargetInLocal(const Calibration& c, const Observation& o) {
  const Eigen::Vector3d u = GimbalDirectionOfReading(c, o.gimbal_az_deg, o.gimbal_el_deg);
  if (o.reference_is_direction) return c.local_from_gimbal * u;
  return c.local_from_gimbal * (RangeAlongRay(c, u, o) * u + c.translation_in_gimbal);
}

ObservationResidual ResidualOf(const Calibration& c, const Observation& o, double* cos_ref_el) {
  ObservationResidual r;
  const Eigen::Vector3d model = ModelTargetInLocal(c, o);
  const Eigen::Vector3d& x = o.target_in_local;
  // Differences of angles as the angle of one vector relative to the other: one atan2 each,
  // already wrapped to (-180, 180].
  // sqrt, not hypot (several times slower): coordinates are at most 1e12, their squares finite.
  const double h1 = std::sqrt(x.x() * x.x() + x.y() * x.y());
  const double h2 = std::sqrt(model.x() * model.x() + model.y() * model.y());
  double az;
  if (c.convention == AzimuthConvention::kNorthClockwise) {  // az = atan2(x, y)
    az = internal::SmallAngleAtan2(x.x() * model.y() - x.y() * model.x(),
                                   x.y() * model.y() + x.x() * model.x());
  } else {  // az = atan2(y, x)
    az = internal::SmallAngleAtan2(x.y() * model.x() - x.x() * model.y(),
                                   x.x() * model.x() + x.y() * model.y());
  }
  r.az_deg = RadToDeg(az);
  if (r.az_deg <= -180.0) r.az_deg += 360.0;
  r.el_deg =
      RadToDeg(internal::SmallAngleAtan2(x.z() * h2 - h1 * model.z(), h1 * h2 + x.z() * model.z()));
  if (o.has_gimbal_range() && !o.reference_is_direction) {
    const Eigen::Vector3d p = c.local_from_gimbal.transpose() * x - c.translation_in_gimbal;
    r.range = o.gimbal_range - c.range_terms.Reading(p.norm());
  }
  if (cos_ref_el != nullptr) *cos_ref_el = h1 / x.norm();
  return r;
}

namespace {

struct Sums {
  double az2 = 0, el2 = 0, sky2 = 0, el = 0;
  int n = 0;
  void Add(const ObservationResidual& r, double cos_el) {
    az2 += r.az_deg * r.az_deg;
    el2 += r.el_deg * r.el_deg;
    sky2 += r.az_deg * r.az_deg * cos_el * cos_el + r.el_deg * r.el_deg;
    el += r.el_deg;
    ++n;
  }
  void Merge(const Sums& o) { az2 += o.az2, el2 += o.el2, sky2 += o.sky2, el += o.el, n += o.n; }
  ResidualStatistics Statistics() const {
    ResidualStatistics s;
    if (n == 0) return s;
    s.rms_az_deg = std::sqrt(az2 / n);
    s.rms_el_deg = std::sqrt(el2 / n);
    s.sky_rms_arcsec = std::sqrt(sky2 / n) * 3600.0;
    s.mean_el_deg = el / n;
    return s;
  }
};

// Runs fn(i, sums) over the observations on up to `threads` threads, merging per-chunk sums.
template <typename Fn>
Sums Accumulate(int n, int threads, Fn fn) {
  const int chunks = internal::NumChunks(n, threads);
  std::vector<Sums> partial(chunks);
  internal::ParallelForChunks(n, chunks, [&](int k, int begin, int end) {
    Sums local;  // on this thread's stack: no cache line shared with another chunk's sums
    for (int i = begin; i < end; ++i) fn(i, &local);
    partial[k] = local;
  });
  Sums total;
  for (const Sums& p : partial) total.Merge(p);
  return total;
}

}  // namespace

std::vector<ObservationResidual> ComputeResiduals(const Calibration& c, const ObservationSet& set,
                                                  ResidualStatistics* statistics, int num_threads,
                                                  const std::vector<bool>* skip) {
  std::vector<ObservationResidual> out;
  internal::ReserveLarge(&out, set.observations.size(), num_threads);
  out.resize(set.observations.size());
  const Sums sums = Accumulate(set.size(), num_threads, [&](int i, Sums* s) {
    double cos_el = 1.0;
    out[i] = ResidualOf(c, set.observations[i], &cos_el);
    out[i].masked = set.observations[i].masked();
    if (!out[i].masked && (skip == nullptr || !(*skip)[i])) s->Add(out[i], cos_el);
  });
  if (statistics != nullptr) *statistics = sums.Statistics();
  return out;
}

ResidualStatistics ComputeResidualStatistics(const Calibration& c, const ObservationSet& set,
                                             const std::vector<bool>* skip, int num_threads) {
  return Accumulate(set.size(), num_threads,
                    [&](int i, Sums* s) {
                      if (set.observations[i].masked() || (skip != nullptr && (*skip)[i])) return;
                      // Two statements: the order of a call's arguments is unspecified, and
                      // cos_el must be read after ResidualOf() set it.
                      double cos_el = 1.0;
                      const ObservationResidual r = ResidualOf(c, set.observations[i], &cos_el);
                      s->Add(r, cos_el);
                    })
      .Statistics();
}

}  // namespace eocal
