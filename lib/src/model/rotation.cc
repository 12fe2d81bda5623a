#include "eocal/rotation.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "eocal/angles.h"

namespace eocal {

Eigen::Matrix3d RotationX(double angle_deg) {
  const double c = std::cos(DegToRad(angle_deg)), s = std::sin(DegToRad(angle_deg));
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

Eigen::Matrix3d RotationY(double angle_deg) {
  const double c = std::cos(DegToRad(angle_deg)), s = std::sin(DegToRad(angle_deg));
  Eigen::Matrix3d r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}

Eigen::Matrix3d RotationZ(double angle_deg) {
  const double c = std::cos(DegToRad(angle_deg)), s = std::sin(DegToRad(angle_deg));
  Eigen::Matrix3d r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

Eigen::Matrix3d RotationFromEulerXyz(const EulerXyzDeg& euler) {
  return RotationZ(euler.yaw_deg) * RotationY(euler.pitch_deg) * RotationX(euler.roll_deg);
}

EulerXyzDeg EulerXyzFromRotation(const Eigen::Matrix3d& r) {
  // R = [cy cp, cy sp sr - sy cr, cy sp cr + sy sr;
  //      sy cp, sy sp sr + cy cr, sy sp cr - cy sr;
  //      -sp,   cp sr,            cp cr]
  EulerXyzDeg e;
  const double cp = std::hypot(r(0, 0), r(1, 0));
  e.pitch_deg = RadToDeg(std::atan2(-r(2, 0), cp));
  // cp below ~1e-12 means |pitch| is within ~2e-10 deg of 90: gimbal lock.
  if (cp > 1e-12) {
    e.roll_deg = RadToDeg(std::atan2(r(2, 1), r(2, 2)));
    e.yaw_deg = RadToDeg(std::atan2(r(1, 0), r(0, 0)));
  } else {
    // With cp = 0 and roll = 0: r01 = -sy, r11 = cy.
    e.roll_deg = 0.0;
    e.yaw_deg = RadToDeg(std::atan2(-r(0, 1), r(1, 1)));
  }
  return e;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace eocal
