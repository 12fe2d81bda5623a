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
  for (size_t k = 0; k < c.first_order.ids.size(); ++k) {
    s.first_order_ids.push_back(c.first_order.ids[k]);
    s.first_order.push_back(c.first_order.arcsec[k] / kArcsecPerRad);
  }
  s.with_terms = c.terms.Any() || c.range_terms.Any() || s.has_first_order();
  return s;
}

void SolverState::AddFirstOrderTerm(int term) {
  for (int id : first_order_ids)
    if (id == term) return;
  first_order_ids.push_back(term);
  first_order.push_back(0.0);
  with_terms = true;
}

void FirstOrderCorrectionOf(const PointingObservation& o, const std::vector<int>& ids,
                            const double* first_order, double* d_az, double* d_el) {
  const TermArguments at = FirstOrderArgumentsOf(o);
  *d_az = 0.0, *d_el = 0.0;
  for (size_t k = 0; k < ids.size(); ++k) {
    double a, e;
    FirstOrderBasis(ids[k], at, &a, &e);
    *d_az += a * first_order[k];
    *d_el += e * first_order[k];
  }
}

std::vector<double> FirstOrderBasisOf(const PointingObservation& o, const std::vector<int>& ids) {
  const TermArguments at = FirstOrderArgumentsOf(o);
  std::vector<double> basis(2 * ids.size());
  for (size_t k = 0; k < ids.size(); ++k)
    FirstOrderBasis(ids[k], at, &basis[2 * k], &basis[2 * k + 1]);
  return basis;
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
  for (size_t k = 0; k < first_order_ids.size(); ++k)
    c.first_order.Set(first_order_ids[k], first_order[k] * kArcsecPerRad);
  c.convention = convention;
  return c;
}

EvaluationPoint::EvaluationPoint(const SolverState& s)
    : state(&s), cos_d(std::cos(s.d[0])), sin_d(std::sin(s.d[0])), frame(MakeAxisFrame(s.terms)) {}

int EvaluateAt(const PointingObservation& o, AzimuthConvention c, const EvaluationPoint& at,
               double* r) {
  const SolverState& s = *at.state;
  if (s.has_first_order()) {
    double d_az, d_el;
    FirstOrderCorrectionOf(o, s.first_order_ids, s.first_order.data(), &d_az, &d_el);
    const double d = s.d[0] + d_el;
    return EvaluateTermsResiduals(WithAzimuthShift(o, d_az), s.q, s.t, &d, s.terms, s.range_terms,
                                  at.frame, r);
  }
  if (s.with_terms)
    return EvaluateTermsResiduals(o, s.q, s.t, s.d, s.terms, s.range_terms, at.frame, r);
  return EvaluatePointingResidualsAnalytic(o, c, s.q, s.t, at.cos_d, at.sin_d, r, nullptr);
}

}  // namespace internal
}  // namespace eocal
