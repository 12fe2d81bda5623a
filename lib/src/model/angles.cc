#include "eocal/angles.h"

#include <cmath>

namespace eocal {

Eigen::Vector3d UnitVectorFromAzEl(double az_deg, double el_deg, AzimuthConvention convention) {
  const double az = DegToRad(az_deg);
  const double el = DegToRad(el_deg);
  const double ce = std::cos(el);
  const double se = std::sin(el);
  const double ca = std::cos(az);
  const double sa = std::sin(az);
  if (convention == AzimuthConvention::kNorthClockwise) {
    return Eigen::Vector3d(ce * sa, ce * ca, se);
  }
  return Eigen::Vector3d(ce * ca, ce * sa, se);
}

AzEl AzElFromVector(const Eigen::Vector3d& v, AzimuthConvention convention) {
  const double horizontal = std::hypot(v.x(), v.y());
  AzEl out;
  out.el_deg = RadToDeg(std::atan2(v.z(), horizontal));
  const double az = convention == AzimuthConvention::kNorthClockwise ? std::atan2(v.x(), v.y())
                                                                     : std::atan2(v.y(), v.x());
  out.az_deg = WrapDeg360(RadToDeg(az));
  return out;
}

double WrapDeg360(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  if (w >= 360.0) w -= 360.0;  // -1e-17 + 360 rounds to 360.
  return w;
}

double WrapDeg180(double deg) {
  double w = std::fmod(deg, 360.0);  // (-360, 360)
  if (w > 180.0) w -= 360.0;
  if (w <= -180.0) w += 360.0;
  return w;
}

}  // namespace eocal
