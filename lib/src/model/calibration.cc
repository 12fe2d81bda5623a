#include "eocal/calibration.h"

#include <algorithm>
#include <cmath>

#include "model/axis_frame.h"

namespace eocal {

double Calibration::TermValue(int term) const {
  if (IsFirstOrderTerm(term)) return first_order.Value(term);
  if (term < kNumAxisTerms) return terms.arcsec[term];
  return term == kTermRC ? range_terms.constant_m : range_terms.scale_ppm;
}

void Calibration::SetTermValue(int term, double value) {
  if (IsFirstOrderTerm(term)) {
    first_order.Set(term, value);
  } else if (term < kNumAxisTerms) {
    terms.arcsec[term] = value;
  } else if (term == kTermRC) {
    range_terms.constant_m = value;
  } else {
    range_terms.scale_ppm = value;
  }
}

Calibration Calibration::FromParameters(const EulerXyzDeg& euler,
                                        const Eigen::Vector3d& translation, double pitch_offset_deg,
                                        AzimuthConvention convention) {
  Calibration c;
  c.local_from_gimbal = RotationFromEulerXyz(euler);
  c.translation_in_gimbal = translation;
  c.pitch_offset_deg = pitch_offset_deg;
  c.convention = convention;
  return c;
}

EulerXyzDeg Calibration::Euler() const { return EulerXyzFromRotation(local_from_gimbal); }

EulerXyzDeg Calibration::InverseEuler() const {
  return EulerXyzFromRotation(local_from_gimbal.transpose());
}

Eigen::Matrix<double, 7, 1> Calibration::ParameterVector() const {
  const EulerXyzDeg e = Euler();
  Eigen::Matrix<double, 7, 1> v;
  v << e.roll_deg, e.pitch_deg, e.yaw_deg, translation_in_gimbal, pitch_offset_deg;
  return v;
}

std::vector<int> TermIdsOf(const Calibration& c) {
  std::vector<int> ids;
  for (int k = 0; k < kNumTerms; ++k) ids.push_back(k);
  ids.insert(ids.end(), c.first_order.ids.begin(), c.first_order.ids.end());
  return ids;
}

bool HasAnyTerm(const Calibration& c) {
  return c.terms.Any() || c.range_terms.Any() || c.first_order.Any();
}

namespace {

// The rigorous direction of a reading already corrected by the first-order terms.
Eigen::Vector3d RigorousDirection(const Calibration& c, double az_deg, double el_deg) {
  if (!c.terms.Any()) return UnitVectorFromAzEl(az_deg, el_deg + c.pitch_offset_deg, c.convention);
  double terms_rad[kNumAxisTerms];
  for (int k = 0; k < kNumAxisTerms; ++k) terms_rad[k] = c.terms.arcsec[k] / kArcsecPerRad;
  Eigen::Vector3d v;
  GimbalDirection(std::cos(DegToRad(az_deg)), std::sin(DegToRad(az_deg)), DegToRad(el_deg),
                  DegToRad(c.pitch_offset_deg), terms_rad, v.data());
  return v;
}

}  // namespace

Eigen::Vector3d GimbalDirectionOfReadingAt(const Calibration& c, double az_deg, double el_deg,
                                           const Eigen::Vector3d& observed_in_local) {
  if (!c.first_order.Any()) return RigorousDirection(c, az_deg, el_deg);
  const AzEl observed = AzElFromVector(observed_in_local, AzimuthConvention::kNorthClockwise);
  TermArguments at;
  at.observed_az = DegToRad(observed.az_deg), at.observed_el = DegToRad(observed.el_deg);
  at.encoder_az = DegToRad(az_deg), at.encoder_el = DegToRad(el_deg);
  double d_az = 0.0, d_el = 0.0;
  c.first_order.Correction(at, &d_az, &d_el);
  return RigorousDirection(c, az_deg + RadToDeg(d_az), el_deg + RadToDeg(d_el));
}

namespace {

// The direction of a reading whose first-order terms are evaluated at the observed position
// observed_of(v) of its own direction v, by fixed point: the position moves by the corrections
// (arcseconds to arcminutes), so a few passes reach double precision.
template <typename ObservedOf>
Eigen::Vector3d DirectionAtItsObservedPosition(const Calibration& c, double az_deg, double el_deg,
                                               const ObservedOf& observed_of) {
  Eigen::Vector3d v = RigorousDirection(c, az_deg, el_deg);
  for (int pass = 0; c.first_order.Any() && pass < 8; ++pass) {
    const Eigen::Vector3d next = GimbalDirectionOfReadingAt(c, az_deg, el_deg, observed_of(v));
    const double change = (next - v).norm();
    v = next;
    if (change < 1e-15) break;
  }
  return v;
}

}  // namespace

Eigen::Vector3d GimbalDirectionOfReading(const Calibration& c, double az_deg, double el_deg) {
  return DirectionAtItsObservedPosition(
      c, az_deg, el_deg, [&](const Eigen::Vector3d& v) { return c.local_from_gimbal * v; });
}

Eigen::Vector3d PointInGimbal(const Calibration& c, const GimbalReading& reading) {
  const double range = c.range_terms.Corrected(reading.range);
  if (!(reading.range > 0.0))
    return range * GimbalDirectionOfReading(c, reading.az_deg, reading.el_deg);
  // The first-order terms are evaluated at the target's direction from the local origin (as in
  // the fit): the located point.
  return range *
         DirectionAtItsObservedPosition(
             c, reading.az_deg, reading.el_deg, [&](const Eigen::Vector3d& v) {
               return Eigen::Vector3d(c.local_from_gimbal * (range * v + c.translation_in_gimbal));
             });
}

Eigen::Vector3d TargetInLocal(const Calibration& c, const GimbalReading& reading) {
  return c.local_from_gimbal * (PointInGimbal(c, reading) + c.translation_in_gimbal);
}

Eigen::Vector3d DirectionInLocal(const Calibration& c, double az_deg, double el_deg) {
  return c.local_from_gimbal * GimbalDirectionOfReading(c, az_deg, el_deg);
}

namespace {

// `observed_in_local`: the target's direction (or position) in the local frame, where the
// first-order terms are evaluated.
GimbalReading CommandForPointInGimbal(const Calibration& c, const Eigen::Vector3d& p, double range,
                                      int face, const Eigen::Vector3d& observed_in_local) {
  const AzEl azel = AzElFromVector(p, c.convention);
  GimbalReading cmd;
  // Face 2 ("plunged"): the gimbal reads az + 180, 180 - el for the same direction.
  const bool face2 = face == 2;
  cmd.az_deg = face2 ? WrapDeg360(azel.az_deg + 180.0) : azel.az_deg;
  cmd.el_deg = face2 ? 180.0 - azel.el_deg - c.pitch_offset_deg : azel.el_deg - c.pitch_offset_deg;
  cmd.range = range;
  if (c.terms.Any() || c.first_order.Any()) {
    // Fixed point: move the reading by the angular error of its rigorous direction. The terms are
    // small (arcseconds to arcminutes), so a few passes reach double precision.
    for (int pass = 0; pass < 20; ++pass) {
      const AzEl got = AzElFromVector(
          GimbalDirectionOfReadingAt(c, cmd.az_deg, cmd.el_deg, observed_in_local), c.convention);
      const double daz = WrapDeg180(azel.az_deg - got.az_deg), del = azel.el_deg - got.el_deg;
      cmd.az_deg = WrapDeg360(cmd.az_deg + daz);
      cmd.el_deg += face2 ? -del : del;
      if (std::abs(daz) < 1e-13 && std::abs(del) < 1e-13) break;
    }
  }
  return cmd;
}

}  // namespace

GimbalReading GimbalCommandForTarget(const Calibration& c, const Eigen::Vector3d& target_in_local,
                                     int face) {
  const Eigen::Vector3d p =
      c.local_from_gimbal.transpose() * target_in_local - c.translation_in_gimbal;
  return CommandForPointInGimbal(c, p, c.range_terms.Reading(p.norm()), face, target_in_local);
}

bool IsAtSensorOrigin(const Calibration& c, const Eigen::Vector3d& target_in_local) {
  const Eigen::Vector3d p =
      c.local_from_gimbal.transpose() * target_in_local - c.translation_in_gimbal;
  return p.norm() <= 1e-9 * std::max(1.0, target_in_local.norm());
}

GimbalReading GimbalCommandForDirection(const Calibration& c,
                                        const Eigen::Vector3d& direction_in_local, int face) {
  return CommandForPointInGimbal(c, c.local_from_gimbal.transpose() * direction_in_local, 0.0, face,
                                 direction_in_local);
}

}  // namespace eocal
