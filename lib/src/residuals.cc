#include "eocal/residuals.h"

#include <algorithm>
#include <cmath>
#include <thread>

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

ObservationResidual ResidualOf(const Calibration& c, const Observation& o, double* cos_ref_el) {
  ObservationResidual r;
  const Eigen::Vector3d model = ModelTargetInLocal(c, o);
  const AzEl ref = AzElFromVector(o.target_in_local, c.convention);
  const AzEl mod = AzElFromVector(model, c.convention);
  r.az_deg = WrapDeg180(ref.az_deg - mod.az_deg);
  r.el_deg = ref.el_deg - mod.el_deg;
  if (o.has_gimbal_range() && !o.reference_is_direction) {
    const Eigen::Vector3d p =
        c.local_from_gimbal.transpose() * o.target_in_local - c.translation_in_gimbal;
    r.range = o.gimbal_range - p.norm();
  }
  if (cos_ref_el != nullptr) {
    const Eigen::Vector3d& x = o.target_in_local;
    *cos_ref_el = std::hypot(x.x(), x.y()) / x.norm();
  }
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
  void Merge(const Sums& o) {
    az2 += o.az2, el2 += o.el2, sky2 += o.sky2, el += o.el, n += o.n;
  }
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

// Runs fn(i) over the observations on up to `threads` threads, merging per-chunk sums.
template <typename Fn>
Sums Accumulate(int n, int threads, Fn fn) {
  std::vector<Sums> partial(std::max(1, threads));
  const int chunks = static_cast<int>(partial.size());
  const int chunk = (n + chunks - 1) / chunks;
  std::vector<std::thread> pool;
  auto work = [&](int k) {
    const int begin = k * chunk, end = std::min(n, begin + chunk);
    for (int i = begin; i < end; ++i) fn(i, &partial[k]);
  };
  const bool parallel = chunks > 1 && n >= 10000;
  if (parallel) {
    for (int k = 1; k < chunks; ++k) pool.emplace_back(work, k);
    work(0);
    for (std::thread& t : pool) t.join();
  } else {
    for (int k = 0; k < chunks; ++k) work(k);
  }
  Sums total;
  for (const Sums& p : partial) total.Merge(p);
  return total;
}

}  // namespace

std::vector<ObservationResidual> ComputeResiduals(const Calibration& c, const ObservationSet& set,
                                                  ResidualStatistics* statistics, int num_threads) {
  std::vector<ObservationResidual> out(set.observations.size());
  const Sums sums = Accumulate(set.size(), num_threads, [&](int i, Sums* s) {
    double cos_el = 1.0;
    out[i] = ResidualOf(c, set.observations[i], &cos_el);
    out[i].id = set.observations[i].id;
    s->Add(out[i], cos_el);
  });
  if (statistics != nullptr) *statistics = sums.Statistics();
  return out;
}

ResidualStatistics ComputeResidualStatistics(const Calibration& c, const ObservationSet& set,
                                             const std::vector<bool>* skip, int num_threads) {
  return Accumulate(set.size(), num_threads, [&](int i, Sums* s) {
           if (skip != nullptr && (*skip)[i]) return;
           double cos_el = 1.0;
           s->Add(ResidualOf(c, set.observations[i], &cos_el), cos_el);
         })
      .Statistics();
}

}  // namespace eocal
