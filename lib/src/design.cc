#include "eocal/design.h"

#include <Eigen/Geometry>

#include "eocal/pointing_residual.h"

namespace eocal {

Eigen::Matrix<double, kNumParameters, kNumParameters> FisherInformation(
    const RefineOptions& options, const ObservationSet& set, const Calibration& calibration) {
  const double sigma_rad = options.sigma_arcsec / kArcsecPerRad;
  // The whitened residuals of all observations as a function of the 7 parameters.
  struct Params {
    double q[4], t[3], d[1];
  };
  auto params = [&](const Eigen::Matrix<double, kNumParameters, 1>& v) {
    const Calibration c = Calibration::FromParameters(
        {v[kRoll], v[kPitch], v[kYaw]}, v.segment<3>(kTx), v[kPitchOffset], calibration.convention);
    const Eigen::Quaterniond q(c.local_from_gimbal);
    Params p{{q.w(), q.x(), q.y(), q.z()}, {v[kTx], v[kTy], v[kTz]}, {DegToRad(v[kPitchOffset])}};
    return p;
  };
  const Eigen::Matrix<double, kNumParameters, 1> v0 = calibration.ParameterVector();
  // Steps: 1e-5 deg for angles, 1e-5 length units for translations (central differences).
  const double h = 1e-5;
  Params plus[kNumParameters], minus[kNumParameters];
  for (int k = 0; k < kNumParameters; ++k) {
    Eigen::Matrix<double, kNumParameters, 1> a = v0, b = v0;
    a[k] += h;
    b[k] -= h;
    plus[k] = params(a);
    minus[k] = params(b);
  }
  Eigen::Matrix<double, kNumParameters, kNumParameters> info =
      Eigen::Matrix<double, kNumParameters, kNumParameters>::Zero();
  for (const Observation& o : set.observations) {
    const PointingObservation p =
        MakePointingObservation(o, sigma_rad, options.sigma_range, options.use_ranges);
    const int rows = NumPointingResiduals(p);
    Eigen::Matrix<double, 3, kNumParameters> j = Eigen::Matrix<double, 3, kNumParameters>::Zero();
    for (int k = 0; k < kNumParameters; ++k) {
      double rp[3], rm[3];
      EvaluatePointingResiduals(p, calibration.convention, plus[k].q, plus[k].t, plus[k].d, rp);
      EvaluatePointingResiduals(p, calibration.convention, minus[k].q, minus[k].t, minus[k].d, rm);
      for (int r = 0; r < rows; ++r) j(r, k) = (rp[r] - rm[r]) / (2 * h);
    }
    info.noalias() += j.topRows(rows).transpose() * j.topRows(rows);
  }
  return info;
}

}  // namespace eocal
