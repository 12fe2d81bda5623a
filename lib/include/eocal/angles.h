// Azimuth/elevation <-> unit vectors, angle wrapping and unit conversions.
//
// Two azimuth conventions exist (docs/model.md):
//   north_cw (default): u(az, el) = (cos el sin az, cos el cos az, sin el), azimuth
//     clockwise from North (+y), x East, y North, z Up.
//   x_ccw (the paper's): u(az, el) = (cos el cos az, cos el sin az, sin el), azimuth
//     counter-clockwise from +x.
// Both are right-handed frames; only the angle-to-vector mapping differs.
#ifndef EOCAL_ANGLES_H_
#define EOCAL_ANGLES_H_

#include <Eigen/Core>
#include <string>

#include "eocal/types.h"

namespace eocal {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr double kArcsecPerRad = kDegPerRad * 3600.0;

inline double DegToRad(double deg) { return deg * kRadPerDeg; }
inline double RadToDeg(double rad) { return rad * kDegPerRad; }

// Azimuth and elevation, both in degrees.
struct AzEl {
  double az_deg = 0.0;
  double el_deg = 0.0;
};

// Unit vector for azimuth `az_deg` and elevation `el_deg` (degrees, any finite value).
Eigen::Vector3d UnitVectorFromAzEl(double az_deg, double el_deg, AzimuthConvention convention);

// Azimuth in [0, 360) and elevation in [-90, 90] (degrees) of a non-zero vector (any length).
// At the poles (x = y = 0) the azimuth is 0.
AzEl AzElFromVector(const Eigen::Vector3d& v, AzimuthConvention convention);

// Wraps an angle in degrees to [0, 360).
double WrapDeg360(double deg);
// Wraps an angle difference in degrees to (-180, 180].
double WrapDeg180(double deg);

}  // namespace eocal

#endif  // EOCAL_ANGLES_H_
