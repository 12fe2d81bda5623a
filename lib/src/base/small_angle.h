// Internal: atan2 of the angle between nearly parallel vectors (every residual of a calibration),
// several times faster than std::atan2 and as exact.
#ifndef EOCAL_SRC_SMALL_ANGLE_H_
#define EOCAL_SRC_SMALL_ANGLE_H_

#include <cmath>

namespace eocal {
namespace internal {

// atan2(y, x). For x > 0 and |y| <= 1e-3 x (angles below 206 arcsec) by the Taylor series of
// atan(t), t = y / x, to t^7: the first omitted term, t^9 / 9, is below 1.2e-25 of the result,
// so the result is within about an ulp of std::atan2's. Other arguments go to std::atan2.
inline double SmallAngleAtan2(double y, double x) {
  if (x > 0.0 && std::abs(y) <= 1e-3 * x) {
    const double t = y / x, t2 = t * t;
    return t + t * t2 * (-1.0 / 3.0 + t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0)));
  }
  return std::atan2(y, x);
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_SMALL_ANGLE_H_
