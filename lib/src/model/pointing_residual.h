// The measurement model of the refinement, for one observation, templated for automatic
// differentiation (T = double or ceres::Jet). No Ceres headers needed.
//
// The gimbal readings are the measurements; the reference target X (local frame) is known.
// The model predicts the gimbal-frame point p = R^T X - T (eq. 7's inverse; p = R^T X for a
// direction), and compares its direction with the measured direction m = u(a, e + d):
//
//   r_az = atan2(v . t_az, v . m)   ~ (az(p) - a) cos(el)       [rad]
//   r_el = atan2(v . t_el, v . m)   ~ el(p) - (e + d)           [rad]
//   r_range = |p| - rho                                          [length]
//
// where v = p / |p| and t_az, t_el are the unit tangents of the sphere at m along increasing
// azimuth and elevation. This is the gnomonic projection of the predicted direction onto the plane
// tangent at the measured one: smooth everywhere, no 0/360 wrap, no division by cos(el) and
// no NaN at el = +-90 deg; for small errors it equals the classical (dA cos E, dE).
#ifndef EOCAL_POINTING_RESIDUAL_H_
#define EOCAL_POINTING_RESIDUAL_H_

#include <cmath>

#include "base/small_angle.h"
#include "eocal/angles.h"
#include "eocal/axis_terms.h"
#include "eocal/first_order_terms.h"
#include "eocal/observations.h"
#include "model/axis_frame.h"

namespace eocal {

// Rotates `x` by the inverse of the unit quaternion q = (w, x, y, z) (Hamilton, scalar first,
// the Ceres convention): out = R(q)^T x.
template <typename T>
void RotateByConjugate(const T* q, const T* x, T* out) {
  // R^T x = x + 2 w (x cross v') + 2 v' cross (v' cross x)  with v' = -v (the conjugate).
  const T vx = -q[1], vy = -q[2], vz = -q[3], w = q[0];
  const T tx = T(2) * (vy * x[2] - vz * x[1]);
  const T ty = T(2) * (vz * x[0] - vx * x[2]);
  const T tz = T(2) * (vx * x[1] - vy * x[0]);
  out[0] = x[0] + w * tx + (vy * tz - vz * ty);
  out[1] = x[1] + w * ty + (vz * tx - vx * tz);
  out[2] = x[2] + w * tz + (vx * ty - vy * tx);
}

// Unit vector m = u(a, e) and its unit tangents along azimuth and elevation, from cos and sin of
// the azimuth and of the elevation.
template <typename T>
void DirectionAndTangents(double ca, double sa, const T& ce, const T& se,
                          AzimuthConvention convention, T* m, T* t_az, T* t_el) {
  if (convention == AzimuthConvention::kNorthClockwise) {
    m[0] = ce * sa, m[1] = ce * ca, m[2] = se;
    t_az[0] = T(ca), t_az[1] = T(-sa), t_az[2] = T(0);
    t_el[0] = -se * sa, t_el[1] = -se * ca, t_el[2] = ce;
  } else {
    m[0] = ce * ca, m[1] = ce * sa, m[2] = se;
    t_az[0] = T(-sa), t_az[1] = T(ca), t_az[2] = T(0);
    t_el[0] = -se * ca, t_el[1] = -se * sa, t_el[2] = ce;
  }
}

// One observation's data, in solver units (radians, length unit).
struct PointingObservation {
  double target_in_local[3] = {0, 0, 0};
  // cos and sin of the gimbal azimuth and elevation readings (SetGimbalAngles()).
  double cos_az = 1.0, sin_az = 0.0, cos_el = 1.0, sin_el = 0.0;
  double gimbal_range = 0.0;  // used when has_range
  // Whitening: residuals are multiplied by these (sqrt(weight) / sigma).
  double angle_scale = 1.0;  // 1/rad
  double range_scale = 1.0;  // 1/length
  // With a reference of separate horizontal and vertical survey sigmas (WhiteningOf()): the
  // elevation's scale is angle_scale el_ratio, and the whitened range loses range_from_el times
  // the whitened elevation (1 and 0 otherwise; ApplyElevationWhitening()).
  double el_ratio = 1.0, range_from_el = 0.0;
  bool reference_is_direction = false;
  bool has_range = false;

  void SetGimbalAngles(double az_rad, double el_rad) {
    cos_az = std::cos(az_rad);
    sin_az = std::sin(az_rad);
    cos_el = std::cos(el_rad);
    sin_el = std::sin(el_rad);
  }
};

// The whitening of an observation (PointingObservation's angle_scale, el_ratio, range_scale,
// range_from_el).
struct Whitening {
  double angle = 1.0, el_ratio = 1.0, range = 1.0, range_from_el = 0.0;
};

// The whitening of an observation of weight w: sqrt(w * weight_scale) / sigma, for its angles
// (sigma_rad) and its range (sigma_range). A reference position surveyed with sigma_h per
// horizontal axis and sigma_v vertically (the length unit; ObservationSet::reference_sigma) is a
// parameter of the errors-in-variables model with its prior; observed once, it is eliminated
// exactly (at the linearisation, as the Schur complement of its block would be): its error adds
// its covariance projected on the sky and on the line of sight, at the reference's elevation E
// from the local origin and distance rho (the laser range when measured, the distance to the
// gimbal; else the reference's distance from the local origin, which the gimbal is at up to T):
//   azimuth sigma_h^2 / rho^2, elevation (sigma_h^2 sin^2 E + sigma_v^2 cos^2 E) / rho^2,
//   range sigma_h^2 cos^2 E + sigma_v^2 sin^2 E, elevation-range (sigma_v^2 - sigma_h^2) sin E
//   cos E / rho;
// the elevation and the range are whitened together (their 2 x 2 Cholesky factor): the whitened
// range is range_scale r_range - range_from_el w_el. Isotropic (sigma_h = sigma_v) nothing is
// correlated and both angles share one scale.
inline Whitening WhiteningOf(const Observation& o, double sigma_rad, double sigma_range,
                             double weight_scale, double sigma_h, double sigma_v) {
  Whitening out;
  const double w = o.weight * weight_scale;
  const double sw = std::sqrt(w);
  if (!(sigma_h > 0.0 || sigma_v > 0.0) || o.reference_is_direction || w == 0.0) {
    out.angle = sw / sigma_rad;  // bit for bit the scales of an exact reference
    out.range = sw / sigma_range;
    return out;
  }
  const double rho = o.has_gimbal_range() ? o.gimbal_range : o.target_in_local.norm();
  const double angle = sigma_h / rho;
  const double angle_variance = sigma_rad * sigma_rad / w,
               range_variance = sigma_range * sigma_range / w;
  out.angle = 1.0 / std::sqrt(angle_variance + angle * angle);
  if (sigma_h == sigma_v) {
    out.range = 1.0 / std::sqrt(range_variance + sigma_h * sigma_h);
    return out;
  }
  const Eigen::Vector3d& x = o.target_in_local;
  const double sin_e = x.z() / x.norm(), cos_e = std::hypot(x.x(), x.y()) / x.norm();
  const double hh = sigma_h * sigma_h, vv = sigma_v * sigma_v;
  const double el_variance =
      angle_variance + (hh * sin_e * sin_e + vv * cos_e * cos_e) / (rho * rho);
  const double a = std::sqrt(el_variance);
  out.el_ratio = 1.0 / a / out.angle;
  const double b = (vv - hh) * sin_e * cos_e / rho / a;  // the elevation-range covariance / a
  const double c = std::sqrt(range_variance + hh * cos_e * cos_e + vv * sin_e * sin_e - b * b);
  out.range = 1.0 / c;
  out.range_from_el = b / c;
  return out;
}

// The solver's view of an observation: sigma_rad the angle standard deviation (radians),
// sigma_range that of a laser range; the laser range is used when `use_range` and measured. The
// weight is o.weight * weight_scale (WeightNormalization(), observations.h); the reference's
// survey sigmas (WhiteningOf()): horizontal, and vertical (negative: the horizontal).
inline PointingObservation MakePointingObservation(const Observation& o, double sigma_rad,
                                                   double sigma_range, bool use_range,
                                                   double weight_scale = 1.0,
                                                   double reference_sigma = 0.0,
                                                   double reference_sigma_vertical = -1.0) {
  PointingObservation p;
  for (int k = 0; k < 3; ++k) p.target_in_local[k] = o.target_in_local[k];
  p.reference_is_direction = o.reference_is_direction;
  p.SetGimbalAngles(DegToRad(o.gimbal_az_deg), DegToRad(o.gimbal_el_deg));
  p.has_range = use_range && o.has_gimbal_range();
  p.gimbal_range = p.has_range ? o.gimbal_range : 0.0;
  const Whitening w =
      WhiteningOf(o, sigma_rad, sigma_range, weight_scale, reference_sigma,
                  reference_sigma_vertical < 0.0 ? reference_sigma : reference_sigma_vertical);
  p.angle_scale = w.angle, p.range_scale = w.range;
  p.el_ratio = w.el_ratio, p.range_from_el = w.range_from_el;
  return p;
}

// The whitening of the elevation and the range of a reference with separate horizontal and
// vertical survey sigmas (PointingObservation::el_ratio, range_from_el) on `rows` rows of
// `width` values (the residuals: width 1; Jacobian rows: their width), whose angles were
// whitened by angle_scale: row 1 times el_ratio, then row 2 less range_from_el times row 1.
template <typename T>
void ApplyElevationWhitening(const PointingObservation& o, int rows, int width, T* values) {
  if (o.el_ratio == 1.0 && o.range_from_el == 0.0) return;
  for (int c = 0; c < width; ++c) values[width + c] *= o.el_ratio;
  if (rows < 3) return;
  for (int c = 0; c < width; ++c) values[2 * width + c] -= o.range_from_el * values[width + c];
}

// The predicted gimbal-frame point of an observation (eq. 7): p = R^T X - T, or R^T X for a
// direction.
template <typename T>
void PredictedPointInGimbal(const PointingObservation& o, const T* q, const T* t, T* p) {
  const T x[3] = {T(o.target_in_local[0]), T(o.target_in_local[1]), T(o.target_in_local[2])};
  RotateByConjugate(q, x, p);
  if (!o.reference_is_direction) {
    p[0] -= t[0];
    p[1] -= t[1];
    p[2] -= t[2];
  }
}

// The whitened residuals of a predicted point p against the measured direction m with its unit
// tangents: the gnomonic angles atan2(p.t, p.m) (scale invariant: p need not be normalised) and,
// when the range is measured, |p| minus the true range.
template <typename T>
void GnomonicResiduals(const PointingObservation& o, const T* p, const T* m, const T* t_az,
                       const T* t_el, const T& true_range, T* residuals) {
  using std::atan2;
  using std::sqrt;
  const T pm = p[0] * m[0] + p[1] * m[1] + p[2] * m[2];
  const T pa = p[0] * t_az[0] + p[1] * t_az[1] + p[2] * t_az[2];
  const T pe = p[0] * t_el[0] + p[1] * t_el[1] + p[2] * t_el[2];
  residuals[0] = atan2(pa, pm) * o.angle_scale;
  residuals[1] = atan2(pe, pm) * o.angle_scale;
  if (o.has_range && !o.reference_is_direction) {
    residuals[2] = (sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - true_range) * o.range_scale;
  }
  ApplyElevationWhitening(o, (o.has_range && !o.reference_is_direction) ? 3 : 2, 1, residuals);
}

// Number of residuals of an observation: 2 angles, plus the range when measured (and the
// reference is a position).
inline int NumPointingResiduals(const PointingObservation& o) {
  return (o.has_range && !o.reference_is_direction) ? 3 : 2;
}

// Evaluates the whitened residuals. q: unit quaternion (w, x, y, z) of local_from_gimbal;
// t: translation in the gimbal frame; d_rad: pitch offset in radians.
template <typename T>
void EvaluatePointingResiduals(const PointingObservation& o, AzimuthConvention convention,
                               const T* q, const T* t, const T* d_rad, T* residuals) {
  using std::atan2;
  using std::sqrt;
  T p[3];
  PredictedPointInGimbal(o, q, t, p);
  using std::cos;
  using std::sin;
  // cos and sin of e + d by the addition formulas.
  const T cd = cos(d_rad[0]), sd = sin(d_rad[0]);
  const T ce = o.cos_el * cd - o.sin_el * sd;
  const T se = o.sin_el * cd + o.cos_el * sd;
  T m[3], t_az[3], t_el[3];
  DirectionAndTangents(o.cos_az, o.sin_az, ce, se, convention, m, t_az, t_el);
  GnomonicResiduals(o, p, m, t_az, t_el, T(o.gimbal_range), residuals);
}

// The measured direction m with axis terms (GimbalDirectionInFrame() of the reading; `frame`:
// MakeAxisFrame(terms_rad)) and the unit tangents of the sphere at it along increasing azimuth
// (clockwise from North) and elevation.
// `cos_sin_true_e` as GimbalDirectionInFrame()'s; `inv_h` (may be null) receives 1 / |m_xy|, or 0
// at the zenith, where the tangents are the reading's (constant).
template <typename T>
void TermsDirectionAndTangents(const PointingObservation& o, const AxisFrame<T>& frame,
                               const T& d_rad, const T* terms_rad, T* m, T* t_az, T* t_el,
                               T* cos_sin_true_e = nullptr, T* inv_h = nullptr) {
  using std::sqrt;
  GimbalDirectionInFrame(frame, o.cos_az, o.sin_az, o.cos_el, o.sin_el, d_rad, terms_rad, m,
                         cos_sin_true_e);
  T hx = m[0], hy = m[1];
  T h = sqrt(hx * hx + hy * hy);
  const bool zenith = !(h > T(1e-12));
  if (zenith) {  // the reading's azimuth
    hx = T(o.sin_az), hy = T(o.cos_az), h = T(1);
  }
  if (inv_h != nullptr) *inv_h = zenith ? T(0) : T(1) / h;
  const T ux = hx / h, uy = hy / h;
  t_az[0] = uy, t_az[1] = -ux, t_az[2] = T(0);
  t_el[0] = -m[2] * ux, t_el[1] = -m[2] * uy, t_el[2] = h;
}

// The residuals with axis terms (axis_terms.h; north_cw): the measured direction is the rigorous
// GimbalDirection() of the reading; the tangent basis is that of the sphere at it. With every term
// zero this equals EvaluatePointingResiduals() (to rounding). terms_rad: CA, NPAE, TF, TX (rad).
// range_terms: RC (length unit) and RS as a fraction (ppm x 1e-6); the true range is
// rho + RC + RS rho.
template <typename T>
void EvaluatePointingResidualsWithTerms(const PointingObservation& o, const T* q, const T* t,
                                        const T* d_rad, const T* terms_rad, const T* range_terms,
                                        T* residuals) {
  using std::atan2;
  using std::sqrt;
  T p[3];
  PredictedPointInGimbal(o, q, t, p);
  T m[3], t_az[3], t_el[3];
  TermsDirectionAndTangents(o, MakeAxisFrame(terms_rad), d_rad[0], terms_rad, m, t_az, t_el);
  GnomonicResiduals(o, p, m, t_az, t_el,
                    T(o.gimbal_range) * (T(1) + range_terms[1]) + range_terms[0], residuals);
}

// p = R^T X - T (T only for a position) for a unit q = (w, v), as X - 2 w (v x X) + 2 v x (v x X);
// *v_cross_x receives v x X for PointJacobianForUnitQuaternion().
inline void PointForUnitQuaternion(const PointingObservation& o, const double* q, const double* t,
                                   double* p, double* v_cross_x) {
  const double* x = o.target_in_local;
  const double w = q[0], v0 = q[1], v1 = q[2], v2 = q[3];
  const double c0 = v1 * x[2] - v2 * x[1], c1 = v2 * x[0] - v0 * x[2], c2 = v0 * x[1] - v1 * x[0];
  const double cc0 = v1 * c2 - v2 * c1, cc1 = v2 * c0 - v0 * c2, cc2 = v0 * c1 - v1 * c0;
  p[0] = x[0] - 2 * w * c0 + 2 * cc0;
  p[1] = x[1] - 2 * w * c1 + 2 * cc1;
  p[2] = x[2] - 2 * w * c2 + 2 * cc2;
  if (!o.reference_is_direction)
    for (int k = 0; k < 3; ++k) p[k] -= t[k];
  v_cross_x[0] = c0, v_cross_x[1] = c1, v_cross_x[2] = c2;
}

// d p / d q (3 x 4) of PointForUnitQuaternion(): dp/dw = -2 (v x X); dp/dv = 2 w [X]x +
// 2 (v X^T + (v.X) I - 2 X v^T).
inline void PointJacobianForUnitQuaternion(const PointingObservation& o, const double* q,
                                           const double* v_cross_x, double dp[3][4]) {
  const double* x = o.target_in_local;
  const double w = q[0];
  const double v[3] = {q[1], q[2], q[3]};
  const double vx = v[0] * x[0] + v[1] * x[1] + v[2] * x[2];
  // [X]x = [[0, -x2, x1], [x2, 0, -x0], [-x1, x0, 0]].
  const double xc[3][3] = {{0, -x[2], x[1]}, {x[2], 0, -x[0]}, {-x[1], x[0], 0}};
  for (int a = 0; a < 3; ++a) {
    dp[a][0] = -2 * v_cross_x[a];
    for (int b = 0; b < 3; ++b)
      dp[a][1 + b] = 2 * w * xc[a][b] + 2 * (v[a] * x[b] + (a == b ? vx : 0.0) - 2 * x[a] * v[b]);
  }
}

// d residual / d p of the gnomonic residuals (GnomonicResiduals()) at p with pm = p.m,
// pa = p.t_az, pe = p.t_el: rows az, el and, when `range`, the range (|p| = norm).
inline void GnomonicGradientInPoint(const double* p, const double* m, const double* ta,
                                    const double* te, double pa, double pe, double pm,
                                    double angle_scale, bool range, double norm, double range_scale,
                                    double g[3][3]) {
  const double da = angle_scale / (pa * pa + pm * pm), de = angle_scale / (pe * pe + pm * pm);
  for (int k = 0; k < 3; ++k) {
    g[0][k] = da * (pm * ta[k] - pa * m[k]);
    g[1][k] = de * (pm * te[k] - pe * m[k]);
  }
  if (range) {
    const double inv = norm > 0.0 ? range_scale / norm : 0.0;
    for (int k = 0; k < 3; ++k) g[2][k] = inv * p[k];
  }
}

// The same residuals as EvaluatePointingResiduals() with their analytic Jacobian, for doubles.
// `cos_d`, `sin_d` are cos and sin of the pitch offset (computed once per evaluation). `jacobian`
// (may be null) receives NumPointingResiduals(o) rows of 8 (row-major): d/dq (w, x, y, z: the
// ambient quaternion, for a unit q), d/dt (3), d/dd (1, per radian). Returns the number of
// residuals.
inline int EvaluatePointingResidualsAnalytic(const PointingObservation& o,
                                             AzimuthConvention convention, const double* q,
                                             const double* t, double cos_d, double sin_d,
                                             double* residuals, double* jacobian) {
  double p[3], vxx[3];
  PointForUnitQuaternion(o, q, t, p, vxx);
  const bool position = !o.reference_is_direction;
  // m = u(a, e + d) and its tangents, from the precomputed trigonometry.
  const double ce = o.cos_el * cos_d - o.sin_el * sin_d;
  const double se = o.sin_el * cos_d + o.cos_el * sin_d;
  const double ca = o.cos_az, sa = o.sin_az;
  double m[3], ta[3], te[3];
  DirectionAndTangents(ca, sa, ce, se, convention, m, ta, te);
  const double pm = p[0] * m[0] + p[1] * m[1] + p[2] * m[2];
  const double pa = p[0] * ta[0] + p[1] * ta[1];
  const double pe = p[0] * te[0] + p[1] * te[1] + p[2] * te[2];
  const double s = o.angle_scale;
  residuals[0] = internal::SmallAngleAtan2(pa, pm) * s;
  residuals[1] = internal::SmallAngleAtan2(pe, pm) * s;
  const bool range = o.has_range && position;
  double norm = 0.0;
  if (range) {
    norm = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    residuals[2] = (norm - o.gimbal_range) * o.range_scale;
  }
  ApplyElevationWhitening(o, range ? 3 : 2, 1, residuals);
  if (jacobian == nullptr) return range ? 3 : 2;

  double g[3][3];
  GnomonicGradientInPoint(p, m, ta, te, pa, pe, pm, s, range, norm, o.range_scale, g);
  const int rows = range ? 3 : 2;
  double dp[3][4];
  PointJacobianForUnitQuaternion(o, q, vxx, dp);
  for (int r = 0; r < rows; ++r) {
    double* row = jacobian + 8 * r;
    for (int c = 0; c < 4; ++c)
      row[c] = g[r][0] * dp[0][c] + g[r][1] * dp[1][c] + g[r][2] * dp[2][c];
    for (int c = 0; c < 3; ++c) row[4 + c] = position ? -g[r][c] : 0.0;
  }
  // d residual / d d.
  jacobian[7] = -s * pa * pe / (pa * pa + pm * pm);
  jacobian[8 + 7] = -s;
  if (range) jacobian[16 + 7] = 0.0;  // the range does not depend on d
  ApplyElevationWhitening(o, rows, 8, jacobian);
  return rows;
}

// Where the first-order terms of an observation are evaluated (first_order_terms.h): the
// reference's direction in the local frame (for a ground target, from the local origin) and the
// reading (north_cw).
inline TermArguments FirstOrderArgumentsOf(const PointingObservation& o) {
  TermArguments at;
  const double* x = o.target_in_local;
  at.observed_az = std::atan2(x[0], x[1]);
  at.observed_el = std::atan2(x[2], std::sqrt(x[0] * x[0] + x[1] * x[1]));
  at.encoder_az = std::atan2(o.sin_az, o.cos_az);
  at.encoder_el = std::atan2(o.sin_el, o.cos_el);
  return at;
}

// The observation with its azimuth reading moved by d_az (rad): a first-order correction.
inline PointingObservation WithAzimuthShift(const PointingObservation& o, double d_az) {
  PointingObservation s = o;
  const double c = std::cos(d_az), sn = std::sin(d_az);
  s.cos_az = o.cos_az * c - o.sin_az * sn;
  s.sin_az = o.sin_az * c + o.cos_az * sn;
  return s;
}

// What EvaluateTermsResiduals() computes on its way that the Jacobian rows reuse.
struct TermsGeometry {
  double p[3], v_cross_x[3];  // PointForUnitQuaternion()
  double m[3], ta[3], te[3];  // TermsDirectionAndTangents()
  double true_e[2];           // cos and sin of the elevation with the index error and terms
  double inv_h;               // 1 / |m_xy|, 0 at the zenith
  double pm, pa, pe;          // p.m, p.t_az, p.t_el
  double norm;                // |p| (with a measured range)
};

// The residuals of EvaluatePointingResidualsWithTerms() (to rounding) for doubles and a unit q,
// the angles by SmallAngleAtan2 (as EvaluatePointingResidualsAnalytic()); `frame`:
// MakeAxisFrame(terms), made once for many observations. Every pass that evaluates with terms
// (the solve's Jacobian rows, the classifications, the w-tests) goes through here, so that they
// see the same residuals to the bit. `geometry` (may be null) receives the intermediates.
// Returns the number of residuals.
// The same residuals at the predicted point g->p (gimbal frame, already set): the rigorous measured
// direction and its tangents into *g, the gnomonic angles and, with a range, |p| against the true
// range rho (1 + RS) + RC, whitened. The network's readings (their target a parameter,
// network_schur.cc) and EvaluateTermsResiduals() share it.
inline int TermsResidualsAtPoint(const PointingObservation& o, const double* d, const double* terms,
                                 const double* range_terms, const AxisFrame<double>& frame,
                                 double* residuals, TermsGeometry* geometry) {
  TermsGeometry& g = *geometry;
  TermsDirectionAndTangents(o, frame, d[0], terms, g.m, g.ta, g.te, g.true_e, &g.inv_h);
  const double* p = g.p;
  g.pm = p[0] * g.m[0] + p[1] * g.m[1] + p[2] * g.m[2];
  g.pa = p[0] * g.ta[0] + p[1] * g.ta[1];
  g.pe = p[0] * g.te[0] + p[1] * g.te[1] + p[2] * g.te[2];
  residuals[0] = internal::SmallAngleAtan2(g.pa, g.pm) * o.angle_scale;
  residuals[1] = internal::SmallAngleAtan2(g.pe, g.pm) * o.angle_scale;
  g.norm = 0.0;
  if (!o.has_range || o.reference_is_direction) {
    ApplyElevationWhitening(o, 2, 1, residuals);
    return 2;
  }
  g.norm = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  const double true_range = o.gimbal_range * (1.0 + range_terms[1]) + range_terms[0];
  residuals[2] = (g.norm - true_range) * o.range_scale;
  ApplyElevationWhitening(o, 3, 1, residuals);
  return 3;
}

inline int EvaluateTermsResiduals(const PointingObservation& o, const double* q, const double* t,
                                  const double* d, const double* terms, const double* range_terms,
                                  const AxisFrame<double>& frame, double* residuals,
                                  TermsGeometry* geometry = nullptr) {
  TermsGeometry local;
  TermsGeometry& g = geometry != nullptr ? *geometry : local;
  PointForUnitQuaternion(o, q, t, g.p, g.v_cross_x);
  return TermsResidualsAtPoint(o, d, terms, range_terms, frame, residuals, &g);
}

// The derivatives of an AxisFrame over CA (u does not depend on it) and NPAE (b does not).
struct AxisFrameDerivatives {
  double b_ca[3], uxb_ca[3], ub_ca;
  double u_npae[3], uxb_npae[3], ub_npae;
};

inline AxisFrameDerivatives MakeAxisFrameDerivatives(const AxisFrame<double>& f) {
  AxisFrameDerivatives df;
  // b = (-sin CA, cos CA, 0), u = (cos NPAE, 0, sin NPAE).
  df.b_ca[0] = -f.b[1], df.b_ca[1] = f.b[0], df.b_ca[2] = 0.0;
  df.u_npae[0] = -f.u[2], df.u_npae[1] = 0.0, df.u_npae[2] = f.u[0];
  internal::Cross(f.u, df.b_ca, df.uxb_ca);
  internal::Cross(df.u_npae, f.b, df.uxb_npae);
  df.ub_ca = internal::Dot(f.u, df.b_ca);
  df.ub_npae = internal::Dot(df.u_npae, f.b);
  return df;
}

// The derivatives of p.t_az, p.t_el and p.m (EvaluateTermsResiduals(), at its geometry g) over
// the 5 parameters of the measured direction: d, CA, NPAE, TF, TX, analytic. The elevation's
// correction delta = d - TF cos e - TX cot e carries d, TF and TX; the frame carries CA and NPAE.
inline void TermsDirectionDerivatives(const PointingObservation& o, const AxisFrame<double>& f,
                                      const AxisFrameDerivatives& df, const TermsGeometry& g,
                                      double dpa[5], double dpe[5], double dpm[5]) {
  // dv0 / d(delta, CA, NPAE) of v0 = b ce + (u x b) se + u (u.b)(1 - ce), then m = Rz(-a) v0.
  const double ce = g.true_e[0], se = g.true_e[1];
  double dv0[3][3];
  for (int k = 0; k < 3; ++k) {
    dv0[0][k] = -f.b[k] * se + f.uxb[k] * ce + f.u[k] * f.ub * se;
    dv0[1][k] = df.b_ca[k] * ce + df.uxb_ca[k] * se + f.u[k] * df.ub_ca * (1.0 - ce);
    dv0[2][k] = df.uxb_npae[k] * se + (df.u_npae[k] * f.ub + f.u[k] * df.ub_npae) * (1.0 - ce);
  }
  // The tangents from m (TermsDirectionAndTangents()): t_az = (uy, -ux, 0) with
  // (ux, uy) = m_xy / |m_xy|.
  const double* m = g.m;
  const double inv_h = g.inv_h, ux = -g.ta[1], uy = g.ta[0];
  const double* p = g.p;
  double d3[3][3];  // d(pa, pe, pm) / d(delta, CA, NPAE)
  for (int c = 0; c < 3; ++c) {
    const double dm[3] = {dv0[c][0] * o.cos_az + dv0[c][1] * o.sin_az,
                          -dv0[c][0] * o.sin_az + dv0[c][1] * o.cos_az, dv0[c][2]};
    // Zero at the zenith (inv_h = 0): the tangents are the reading's there, constant.
    const double dh = (m[0] * dm[0] + m[1] * dm[1]) * inv_h;
    const double dux = (dm[0] - ux * dh) * inv_h;
    const double duy = (dm[1] - uy * dh) * inv_h;
    d3[0][c] = p[0] * duy - p[1] * dux;  // t_az = (uy, -ux, 0)
    // t_el = (-m2 ux, -m2 uy, h)
    d3[1][c] = -p[0] * (dm[2] * ux + m[2] * dux) - p[1] * (dm[2] * uy + m[2] * duy) + p[2] * dh;
    d3[2][c] = p[0] * dm[0] + p[1] * dm[1] + p[2] * dm[2];
  }
  // d delta / d(d, TF, TX) = (1, -cos e, -cot e) at the encoder elevation.
  const double cot = o.cos_el / o.sin_el;
  double* out[3] = {dpa, dpe, dpm};
  for (int r = 0; r < 3; ++r) {
    out[r][0] = d3[r][0];
    out[r][1] = d3[r][1];
    out[r][2] = d3[r][2];
    out[r][3] = -o.cos_el * d3[r][0];
    out[r][4] = -cot * d3[r][0];
  }
}

// The angle residuals' derivatives (before the elevation's whitening) over the measured
// direction's 5 parameters d, CA, NPAE, TF, TX (per radian) at g: from TermsDirectionDerivatives(),
// d atan2(y, x) = (x dy - y dx) / (x^2 + y^2). rows[0]: the azimuth's, rows[1]: the elevation's.
inline void TermsAngleRows(const PointingObservation& o, const AxisFrame<double>& f,
                           const AxisFrameDerivatives& df, const TermsGeometry& g,
                           double rows[2][5]) {
  double dpa[5], dpe[5], dpm[5];
  TermsDirectionDerivatives(o, f, df, g, dpa, dpe, dpm);
  const double da = o.angle_scale / (g.pa * g.pa + g.pm * g.pm);
  const double de = o.angle_scale / (g.pe * g.pe + g.pm * g.pm);
  for (int c = 0; c < 5; ++c) {
    rows[0][c] = da * (g.pm * dpa[c] - g.pa * dpm[c]);
    rows[1][c] = de * (g.pm * dpe[c] - g.pe * dpm[c]);
  }
}

}  // namespace eocal

#endif  // EOCAL_POINTING_RESIDUAL_H_
