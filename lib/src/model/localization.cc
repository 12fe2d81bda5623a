#include "eocal/localization.h"

#include <cmath>

namespace eocal {
namespace {

bool Usable(const std::optional<ParameterCovariance>& c) { return c && c->allFinite(); }

// Calibration with parameter k moved by h (ParameterIndex units).
Calibration Perturbed(const Calibration& c, int k, double h) {
  Eigen::Matrix<double, kNumParameters, 1> v = c.ParameterVector();
  v[k] += h;
  Calibration p = Calibration::FromParameters({v[kRoll], v[kPitch], v[kYaw]}, v.segment<3>(kTx),
                                              v[kPitchOffset], c.convention);
  p.terms = c.terms;
  p.range_terms = c.range_terms;
  return p;
}

// First-order propagation: J C J^T with J by central differences (step 1e-6 in each unit).
template <typename Fn>
Eigen::Matrix3d Propagate(const Calibration& c, const ParameterCovariance& cov, Fn f) {
  Eigen::Matrix<double, 3, kNumParameters> j;
  const double h = 1e-6;
  for (int k = 0; k < kNumParameters; ++k)
    j.col(k) = (f(Perturbed(c, k, h)) - f(Perturbed(c, k, -h))) / (2 * h);
  return j * cov * j.transpose();
}

// The command `command_of(calibration)`, with the covariance of (az, el, range) propagated (the
// azimuth unwrapped near the nominal one).
template <typename Fn>
GuidanceCommand CommandWithCovariance(const Calibration& c,
                                      const std::optional<ParameterCovariance>& cov,
                                      Fn command_of) {
  GuidanceCommand out;
  out.command = command_of(c);
  if (Usable(cov)) {
    const double az0 = out.command.az_deg;
    out.covariance = Propagate(c, *cov, [&](const Calibration& p) {
      const GimbalReading g = command_of(p);
      return Eigen::Vector3d(az0 + WrapDeg180(g.az_deg - az0), g.el_deg, g.range);
    });
  }
  return out;
}

// (az, el) of a direction, the azimuth unwrapped near az0 (for differences).
Eigen::Vector3d AzElNear(const Eigen::Vector3d& direction, AzimuthConvention convention,
                         double az0) {
  const AzEl a = AzElFromVector(direction, convention);
  return Eigen::Vector3d(az0 + WrapDeg180(a.az_deg - az0), a.el_deg, 0.0);
}

}  // namespace

LocatedTarget LocateTarget(const Calibration& c, const std::optional<ParameterCovariance>& cov,
                           const GimbalReading& reading) {
  LocatedTarget out;
  out.target_in_local = TargetInLocal(c, reading);
  if (Usable(cov)) {
    out.covariance =
        Propagate(c, *cov, [&](const Calibration& p) { return TargetInLocal(p, reading); });
  }
  return out;
}

GuidanceCommand PointAtTarget(const Calibration& c, const std::optional<ParameterCovariance>& cov,
                              const Eigen::Vector3d& target_in_local) {
  return CommandWithCovariance(
      c, cov, [&](const Calibration& p) { return GimbalCommandForTarget(p, target_in_local); });
}

LocatedDirection LocateDirection(const Calibration& c,
                                 const std::optional<ParameterCovariance>& cov, double az_deg,
                                 double el_deg) {
  LocatedDirection out;
  out.direction_in_local = DirectionInLocal(c, az_deg, el_deg);
  const AzEl a = AzElFromVector(out.direction_in_local, c.convention);
  out.az_deg = a.az_deg;
  out.el_deg = a.el_deg;
  if (Usable(cov)) {
    const Eigen::Matrix3d full = Propagate(c, *cov, [&](const Calibration& p) {
      return AzElNear(DirectionInLocal(p, az_deg, el_deg), c.convention, out.az_deg);
    });
    out.covariance = full.topLeftCorner<2, 2>();
  }
  return out;
}

GuidanceCommand PointAtDirection(const Calibration& c,
                                 const std::optional<ParameterCovariance>& cov,
                                 const Eigen::Vector3d& direction_in_local) {
  // The command's range is 0, and so is its variance.
  return CommandWithCovariance(c, cov, [&](const Calibration& p) {
    return GimbalCommandForDirection(p, direction_in_local);
  });
}

}  // namespace eocal
