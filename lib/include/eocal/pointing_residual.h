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

#include "eocal/angles.h"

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

// Unit vector and its unit tangents along azimuth and elevation, for angles in radians.
template <typename T>
void DirectionAndTangents(const T& az_rad, const T& el_rad, AzimuthConvention convention, T* m,
                          T* t_az, T* t_el) {
  using std::cos;
  using std::sin;
  const T ca = cos(az_rad), sa = sin(az_rad), ce = cos(el_rad), se = sin(el_rad);
  if (convention == AzimuthConvention::kNorthClockwise) {
    m[0] = ce * sa, m[1] = ce * ca, m[2] = se;
    t_az[0] = ca, t_az[1] = -sa, t_az[2] = T(0);
    t_el[0] = -se * sa, t_el[1] = -se * ca, t_el[2] = ce;
  } else {
    m[0] = ce * ca, m[1] = ce * sa, m[2] = se;
    t_az[0] = -sa, t_az[1] = ca, t_az[2] = T(0);
    t_el[0] = -se * ca, t_el[1] = -se * sa, t_el[2] = ce;
  }
}

// One observation's data, in solver units (radians, length unit).
struct PointingObservation {
  double target_in_local[3] = {0, 0, 0};
  bool reference_is_direction = false;
  double gimbal_az_rad = 0.0;
  double gimbal_el_rad = 0.0;
  double gimbal_range = 0.0;  // used when has_range
  bool has_range = false;
  // Whitening: residuals are multiplied by these (sqrt(weight) / sigma).
  double angle_scale = 1.0;  // 1/rad
  double range_scale = 1.0;  // 1/length
};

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
  const T x[3] = {T(o.target_in_local[0]), T(o.target_in_local[1]), T(o.target_in_local[2])};
  T p[3];
  RotateByConjugate(q, x, p);
  if (!o.reference_is_direction) {
    p[0] -= t[0];
    p[1] -= t[1];
    p[2] -= t[2];
  }
  T m[3], t_az[3], t_el[3];
  DirectionAndTangents(T(o.gimbal_az_rad), T(o.gimbal_el_rad) + d_rad[0], convention, m, t_az, t_el);
  const T pm = p[0] * m[0] + p[1] * m[1] + p[2] * m[2];
  const T pa = p[0] * t_az[0] + p[1] * t_az[1];
  const T pe = p[0] * t_el[0] + p[1] * t_el[1] + p[2] * t_el[2];
  // atan2 is scale invariant: no need to normalise p.
  residuals[0] = atan2(pa, pm) * o.angle_scale;
  residuals[1] = atan2(pe, pm) * o.angle_scale;
  if (o.has_range && !o.reference_is_direction) {
    const T norm = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    residuals[2] = (norm - T(o.gimbal_range)) * o.range_scale;
  }
}

}  // namespace eocal

#endif  // EOCAL_POINTING_RESIDUAL_H_
