// Axis-error terms beyond the 7 parameters (TPOINT's names), in the north_cw convention:
//
//   CA    collimation: the optical axis is not perpendicular to the elevation axis. Rigorous: the
//         boresight at zero elevation is rotated by -CA about the vertical, b = (-sin CA, cos CA,
//         0) before the elevation rotation. First order (TPOINT): dA = -CA sec E.
//   NPAE  the elevation axis is not perpendicular to the azimuth axis. Rigorous: the elevation
//         rotation is about the tilted axis (cos NPAE, 0, sin NPAE). First order: dA = -NPAE tan E.
//   TF    tube flexure: the elevation is lowered by TF cos E.           dE = -TF cos E
//   TX    the elevation is lowered by TX cot E.                          dE = -TX cot E
//
// dA, dE are true (observed) minus encoder angles. The azimuth index IA, the elevation index IE and
// the azimuth-axis tilts AN, AW are not terms here: they are the 7 parameters already (for small
// angles in north_cw: yaw ~ IA, pitch offset d ~ IE, roll ~ -AN, pitch ~ -AW); never fit both.
// With every term zero the model is exactly the 7-parameter one.
#ifndef EOCAL_AXIS_TERMS_H_
#define EOCAL_AXIS_TERMS_H_

#include <array>
#include <cmath>
#include <string>

namespace eocal {

enum AxisTerm { kCA = 0, kNPAE, kTF, kTX, kNumAxisTerms };

// "CA", "NPAE", "TF", "TX".
const char* AxisTermName(int term);

// Values in arcseconds (ParameterIndex-like order: AxisTerm).
struct AxisTerms {
  std::array<double, kNumAxisTerms> arcsec{};
  bool Any() const;
};

// The rigorous direction of the optical axis in the gimbal frame (north_cw) for an encoder
// reading: azimuth given by its cos and sin, elevation e_rad, pitch offset d_rad, and the terms in
// radians (ca, npae, tf, tx). v receives a unit vector.
template <typename T>
void GimbalDirection(double cos_a, double sin_a, const T& e_rad, const T& d_rad, const T* terms_rad,
                     T* v) {
  using std::cos;
  using std::sin;
  const T& ca = terms_rad[kCA];
  const T& npae = terms_rad[kNPAE];
  // Elevation with the index error and the elevation-dependent terms (at the encoder elevation).
  const T e =
      e_rad + d_rad - terms_rad[kTF] * cos(e_rad) - terms_rad[kTX] * cos(e_rad) / sin(e_rad);
  // Boresight at zero elevation (collimation), then the rotation by e about the tilted elevation
  // axis u (Rodrigues): v0 = b cos e + (u x b) sin e + u (u.b)(1 - cos e).
  const T b[3] = {-sin(ca), cos(ca), T(0)};
  const T u[3] = {cos(npae), T(0), sin(npae)};
  const T uxb[3] = {u[1] * b[2] - u[2] * b[1], u[2] * b[0] - u[0] * b[2],
                    u[0] * b[1] - u[1] * b[0]};
  const T ub = u[0] * b[0] + u[1] * b[1] + u[2] * b[2];
  const T ce = cos(e), se = sin(e);
  T v0[3];
  for (int k = 0; k < 3; ++k) v0[k] = b[k] * ce + uxb[k] * se + u[k] * ub * (T(1) - ce);
  // Azimuth, clockwise from North: Rz(-a).
  v[0] = v0[0] * cos_a + v0[1] * sin_a;
  v[1] = -v0[0] * sin_a + v0[1] * cos_a;
  v[2] = v0[2];
}

}  // namespace eocal

#endif  // EOCAL_AXIS_TERMS_H_
