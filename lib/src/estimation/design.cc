#include "eocal/design.h"

#include <cmath>

#include "estimation/solver_state.h"

namespace eocal {

Eigen::Matrix<double, kNumParameters, kNumParameters> FisherInformation(
    const MeasurementSigmas& sigmas, const ObservationSet& set, const Calibration& calibration) {
  using Vector7 = Eigen::Matrix<double, kNumParameters, 1>;
  const double sigma_rad = sigmas.angle_arcsec / kArcsecPerRad;
  // The solver state at parameter vector v (the terms of `calibration` kept).
  auto state_at = [&](const Vector7& v) {
    Calibration c = Calibration::FromParameters({v[kRoll], v[kPitch], v[kYaw]}, v.segment<3>(kTx),
                                                v[kPitchOffset], calibration.convention);
    c.terms = calibration.terms;
    c.range_terms = calibration.range_terms;
    return internal::SolverState::FromCalibration(c);
  };
  const Vector7 v0 = calibration.ParameterVector();
  // Steps: 1e-5 deg for angles, 1e-5 length units for translations (central differences).
  const double h = 1e-5;
  internal::SolverState plus[kNumParameters], minus[kNumParameters];
  for (int k = 0; k < kNumParameters; ++k) {
    Vector7 a = v0, b = v0;
    a[k] += h;
    b[k] -= h;
    plus[k] = state_at(a);
    minus[k] = state_at(b);
  }
  Eigen::Matrix<double, kNumParameters, kNumParameters> info =
      Eigen::Matrix<double, kNumParameters, kNumParameters>::Zero();
  const double weight_scale = WeightNormalization(set);
  for (int i = 0; i < set.size(); ++i) {
    const Observation& o = set.observations[i];
    const PointingObservation p =
        MakePointingObservation(o, sigma_rad, sigmas.range, sigmas.use_ranges, weight_scale,
                                set.reference_sigma_of(i), set.reference_sigma_vertical_of(i));
    Eigen::Matrix<double, 3, kNumParameters> j = Eigen::Matrix<double, 3, kNumParameters>::Zero();
    int rows = 0;
    for (int k = 0; k < kNumParameters; ++k) {
      double rp[3], rm[3];
      const internal::SolverState& sp = plus[k];
      const internal::SolverState& sm = minus[k];
      rows = internal::EvaluateAt(p, set.convention, internal::EvaluationPoint(sp), rp);
      internal::EvaluateAt(p, set.convention, internal::EvaluationPoint(sm), rm);
      for (int r = 0; r < rows; ++r) j(r, k) = (rp[r] - rm[r]) / (2 * h);
    }
    info.noalias() += j.topRows(rows).transpose() * j.topRows(rows);
  }
  return info;
}

}  // namespace eocal
