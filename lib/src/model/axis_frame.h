// The rigorous pointing direction with the axis terms (eocal/axis_terms.h), as templates for the
// solver's analytic rows and automatic differentiation: internal to the library.
#ifndef EOCAL_MODEL_AXIS_FRAME_H_
#define EOCAL_MODEL_AXIS_FRAME_H_

#include <cmath>

#include "eocal/axis_terms.h"

namespace eocal {

namespace internal {

// cos and sin of a small angle (a term, the elevation's correction by the index error and the
// terms). For |x| <= 1e-2 rad by their Taylor series to x^8 and x^9 (the first omitted terms
// below 3e-27 and 3e-30 of the results: within about an ulp of std::cos and std::sin, several
// times faster); beyond, and for other types (automatic differentiation), std::cos and std::sin.
inline void CosSinOfSmallAngle(double x, double* c, double* s) {
  if (std::abs(x) <= 1e-2) {
    const double x2 = x * x;
    *c = 1.0 + x2 * (-1.0 / 2 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320))));
    *s = x + x * x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880))));
    return;
  }
  *c = std::cos(x), *s = std::sin(x);
}
template <typename T>
void CosSinOfSmallAngle(const T& x, T* c, T* s) {
  using std::cos;
  using std::sin;
  *c = cos(x), *s = sin(x);
}

// The cross product out = a x b and the dot product a.b of 3-vectors.
template <typename T>
void Cross(const T* a, const T* b, T* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
template <typename T>
T Dot(const T* a, const T* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

}  // namespace internal

// What of the direction depends on the terms only, not on the reading: the boresight at zero
// elevation after the collimation, b = (-sin CA, cos CA, 0), the tilted elevation axis
// u = (cos NPAE, 0, sin NPAE), u x b and u.b. A pass over many readings makes it once.
template <typename T>
struct AxisFrame {
  T b[3], u[3], uxb[3], ub;
};

// terms_rad: CA, NPAE, TF, TX in radians.
template <typename T>
AxisFrame<T> MakeAxisFrame(const T* terms_rad) {
  T cos_ca, sin_ca, cos_npae, sin_npae;
  internal::CosSinOfSmallAngle(terms_rad[kCA], &cos_ca, &sin_ca);
  internal::CosSinOfSmallAngle(terms_rad[kNPAE], &cos_npae, &sin_npae);
  AxisFrame<T> f{{-sin_ca, cos_ca, T(0)}, {cos_npae, T(0), sin_npae}, {}, {}};
  internal::Cross(f.u, f.b, f.uxb);
  f.ub = internal::Dot(f.u, f.b);
  return f;
}

// The rigorous direction of the optical axis in the gimbal frame (north_cw) for an encoder
// reading: azimuth and elevation given by their cos and sin, pitch offset d_rad, the terms in
// radians (ca, npae, tf, tx) and their frame (MakeAxisFrame(terms_rad)). v receives a unit vector;
// `cos_sin_true_e` (may be null) cos and sin of the elevation with the index error and the terms.
template <typename T>
void GimbalDirectionInFrame(const AxisFrame<T>& f, double cos_a, double sin_a, double cos_e,
                            double sin_e, const T& d_rad, const T* terms_rad, T* v,
                            T* cos_sin_true_e = nullptr) {
  // The elevation e = e_enc + delta with the index error and the elevation-dependent terms (at
  // the encoder elevation); cos e and sin e by the addition formulas (no angle recovered from
  // the reading's cos and sin).
  const T delta = d_rad - terms_rad[kTF] * cos_e - terms_rad[kTX] * cos_e / sin_e;
  T cd, sd;
  internal::CosSinOfSmallAngle(delta, &cd, &sd);
  const T ce = cos_e * cd - sin_e * sd, se = sin_e * cd + cos_e * sd;
  if (cos_sin_true_e != nullptr) cos_sin_true_e[0] = ce, cos_sin_true_e[1] = se;
  // The rotation by e about the tilted elevation axis u (Rodrigues):
  // v0 = b cos e + (u x b) sin e + u (u.b)(1 - cos e).
  T v0[3];
  for (int k = 0; k < 3; ++k) v0[k] = f.b[k] * ce + f.uxb[k] * se + f.u[k] * f.ub * (T(1) - ce);
  // Azimuth, clockwise from North: Rz(-a).
  v[0] = v0[0] * cos_a + v0[1] * sin_a;
  v[1] = -v0[0] * sin_a + v0[1] * cos_a;
  v[2] = v0[2];
}

// The same for one reading of elevation e_rad.
template <typename T>
void GimbalDirection(double cos_a, double sin_a, double e_rad, const T& d_rad, const T* terms_rad,
                     T* v) {
  GimbalDirectionInFrame(MakeAxisFrame(terms_rad), cos_a, sin_a, std::cos(e_rad), std::sin(e_rad),
                         d_rad, terms_rad, v);
}

}  // namespace eocal

#endif  // EOCAL_MODEL_AXIS_FRAME_H_
