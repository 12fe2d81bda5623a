#include "estimation/solver_state.h"

#include <Eigen/Geometry>

namespace eocal {
namespace internal {

SolverState SolverState::FromCalibration(const Calibration& c) {
  SolverState s;
  const Eigen::Quaterniond q(c.local_from_gimbal);
  s.q[0] = q.w();
  s.q[1] = q.x();
  s.q[2] = q.y();
  s.q[3] = q.z();
  for (int k = 0; k < 3; ++k) s.t[k] = c.translation_in_gimbal[k];
  s.d[0] = DegToRad(c.pitch_offset_deg);
  for (int k = 0; k < kNumAxisTerms; ++k) s.terms[k] = c.terms.arcsec[k] / kArcsecPerRad;
  s.range_terms[0] = c.range_terms.constant_m;
  s.range_terms[1] = c.range_terms.scale_ppm * 1e-6;
  s.with_terms = c.terms.Any() || c.range_terms.Any();
  return s;
}

Calibration SolverState::ToCalibration(AzimuthConvention convention) const {
  Calibration c;
  const Eigen::Quaterniond quaternion(q[0], q[1], q[2], q[3]);
  c.local_from_gimbal = NearestRotation(quaternion.normalized().toRotationMatrix());
  c.translation_in_gimbal = Eigen::Vector3d(t[0], t[1], t[2]);
  c.pitch_offset_deg = RadToDeg(d[0]);
  for (int k = 0; k < kNumAxisTerms; ++k) c.terms.arcsec[k] = terms[k] * kArcsecPerRad;
  c.range_terms.constant_m = range_terms[0];
  c.range_terms.scale_ppm = range_terms[1] * 1e6;
  c.convention = convention;
  return c;
}

EvaluationPoint::EvaluationPoint(const SolverState& s)
    : state(&s), cos_d(std::cos(s.d[0])), sin_d(std::sin(s.d[0])), frame(MakeAxisFrame(s.terms)) {}

int EvaluateAt(const PointingObservation& o, AzimuthConvention c, const EvaluationPoint& at,
               double* r) {
  const SolverState& s = *at.state;
  if (s.with_terms)
    return EvaluateTermsResiduals(o, s.q, s.t, s.d, s.terms, s.range_terms, at.frame, r);
  return EvaluatePointingResidualsAnalytic(o, c, s.q, s.t, at.cos_d, at.sin_d, r, nullptr);
}

}  // namespace internal
}  // namespace eocal
