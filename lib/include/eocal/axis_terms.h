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

}  // namespace eocal

#endif  // EOCAL_AXIS_TERMS_H_
