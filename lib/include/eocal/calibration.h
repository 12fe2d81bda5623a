// The 7-parameter calibration model (paper eq. 2) and its exact inverse (eq. 7).
//
//   target_in_local = R * (p + T),   p = rho * u(az, el + d)
//
// R = local_from_gimbal rotates gimbal-frame vectors into the local East-North-Up frame, T is the
// sensor origin offset expressed in the gimbal frame (added before rotating, same length unit as
// the ranges), d is the pitch offset in degrees ADDED to the gimbal elevation reading, u is the
// angle-to-vector map of the chosen azimuth convention (angles.h).
#ifndef EOCAL_CALIBRATION_H_
#define EOCAL_CALIBRATION_H_

#include <Eigen/Core>

#include "eocal/angles.h"
#include "eocal/axis_terms.h"
#include "eocal/first_order_terms.h"
#include "eocal/parameters.h"
#include "eocal/rotation.h"

namespace eocal {

// Laser range terms: the true range is rho + RC + RS * 1e-6 * rho for a reading rho.
struct RangeTerms {
  double constant_m = 0.0;  // RC, length unit of the survey
  double scale_ppm = 0.0;   // RS, parts per million
  bool Any() const { return constant_m != 0.0 || scale_ppm != 0.0; }
  double Corrected(double reading) const {
    return reading + constant_m + scale_ppm * 1e-6 * reading;
  }
  double Reading(double true_range) const {
    return (true_range - constant_m) / (1.0 + scale_ppm * 1e-6);
  }
};

// A gimbal reading or command: azimuth and elevation in degrees, slant range in the survey's
// length unit (metres for real surveys).
struct GimbalReading {
  double az_deg = 0.0;
  double el_deg = 0.0;
  double range = 0.0;
};

struct Calibration {
  // R: x_in_local = local_from_gimbal * x_in_gimbal. Orthonormal, det = +1.
  Eigen::Matrix3d local_from_gimbal = Eigen::Matrix3d::Identity();
  // T, in the gimbal frame, same length unit as the ranges.
  Eigen::Vector3d translation_in_gimbal = Eigen::Vector3d::Zero();
  // d, degrees, added to the gimbal elevation reading.
  double pitch_offset_deg = 0.0;
  // The convention of the gimbal's azimuth readings (and of reported angles).
  AzimuthConvention convention = AzimuthConvention::kNorthClockwise;
  // Axis-error terms (axis_terms.h; north_cw only); all zero: the 7-parameter model.
  AxisTerms terms;
  // Laser range constant and scale; zero: the 7-parameter model.
  RangeTerms range_terms;
  // TPOINT's first-order terms (first_order_terms.h; north_cw only), in the order listed.
  FirstOrderTerms first_order;

  // Builds a calibration from Euler angles of R (rotation.h), T and d.
  static Calibration FromParameters(const EulerXyzDeg& euler, const Eigen::Vector3d& translation,
                                    double pitch_offset_deg, AzimuthConvention convention);

  // X-Y-Z Euler angles of R (the reported roll, pitch, yaw).
  EulerXyzDeg Euler() const;
  // The value of a term (parameters.h) in its unit: the axis and first-order terms in arcsec, RC
  // in the length unit, RS in ppm.
  double TermValue(int term) const;
  void SetTermValue(int term, double value);
  // X-Y-Z Euler angles of R^T, computed from R^T (NOT the negated angles; see docs/errata.md).
  EulerXyzDeg InverseEuler() const;
  // The 7 parameters in ParameterIndex order.
  Eigen::Matrix<double, 7, 1> ParameterVector() const;
};

// The unit direction in the gimbal frame of a reading (degrees): u(az, el + d), or with axis
// terms the rigorous direction of axis_terms.h. With first-order terms, which are evaluated at
// the observed position, that position is found by fixed-point iteration.
Eigen::Vector3d GimbalDirectionOfReading(const Calibration& calibration, double az_deg,
                                         double el_deg);
// The same for a reading whose observed position (the target's direction in the local frame) is
// known: the first-order terms evaluated there.
Eigen::Vector3d GimbalDirectionOfReadingAt(const Calibration& calibration, double az_deg,
                                           double el_deg, const Eigen::Vector3d& observed_in_local);
// Every term a calibration can hold a value of: CA NPAE TF TX RC RS, then its first-order terms in
// their order.
std::vector<int> TermIdsOf(const Calibration& calibration);
// Whether the calibration has any term beyond the 7 parameters.
bool HasAnyTerm(const Calibration& calibration);

// The point in the gimbal frame for a reading: p = rho u(az, el + d), rho the laser range reading
// corrected by the range terms.
Eigen::Vector3d PointInGimbal(const Calibration& calibration, const GimbalReading& reading);

// Localisation (forward model, eq. 2): the target position in the local frame for a gimbal
// reading with its laser range.
Eigen::Vector3d TargetInLocal(const Calibration& calibration, const GimbalReading& reading);

// Direction (unit vector, local frame) of a target at infinity seen at (az_deg, el_deg):
// R u(az, el + d); the translation has no effect on directions.
Eigen::Vector3d DirectionInLocal(const Calibration& calibration, double az_deg, double el_deg);

// Guidance (exact inverse, eq. 7): the gimbal command pointing at `target_in_local`:
// p = R^T X - T; az = az(p), el = el(p) - d, range = |p|. The azimuth is in [0, 360). With axis
// terms the reading whose rigorous direction points along p is found by fixed-point iteration.
// `face` 2 gives the "plunged" reading (az + 180, 180 - el for the same direction).
GimbalReading GimbalCommandForTarget(const Calibration& calibration,
                                     const Eigen::Vector3d& target_in_local, int face = 1);

// True when `target_in_local` is at the sensor's origin (within 1e-9 of its distance from the
// local origin, or 1e-9 length units): it has no direction to point at.
bool IsAtSensorOrigin(const Calibration& calibration, const Eigen::Vector3d& target_in_local);

// Guidance for a target at infinity given by its direction in the local frame (range = 0).
GimbalReading GimbalCommandForDirection(const Calibration& calibration,
                                        const Eigen::Vector3d& direction_in_local, int face = 1);

}  // namespace eocal

#endif  // EOCAL_CALIBRATION_H_
