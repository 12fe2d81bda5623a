// Extrinsic X-Y-Z Euler angles <-> rotation matrices.
//
// R = Rz(yaw) * Ry(pitch) * Rx(roll): rotate about the fixed X axis by roll, then about the
// fixed Y axis by pitch, then about the fixed Z axis by yaw (the paper's gamma, beta, alpha,
// sec. 4.3). Angles in degrees. Rotations are active: x_in_b = R * x_in_a.
#ifndef EOCAL_ROTATION_H_
#define EOCAL_ROTATION_H_

#include <Eigen/Core>

namespace eocal {

// Extrinsic X-Y-Z Euler angles, degrees.
struct EulerXyzDeg {
  double roll_deg = 0.0;   // about X, in [-180, 180]
  double pitch_deg = 0.0;  // about Y, in [-90, 90]
  double yaw_deg = 0.0;    // about Z, in [-180, 180]
};

// Elementary rotations; angle in degrees.
Eigen::Matrix3d RotationX(double angle_deg);
Eigen::Matrix3d RotationY(double angle_deg);
Eigen::Matrix3d RotationZ(double angle_deg);

// R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d RotationFromEulerXyz(const EulerXyzDeg& euler);

// The X-Y-Z angles of a rotation matrix, pitch in [-90, 90]. At the singularity
// pitch = +-90 deg (gimbal lock) only yaw -+ roll is defined: roll is set to 0 and the whole
// rotation about Z is reported in yaw, so that RotationFromEulerXyz() gives back `rotation`.
EulerXyzDeg EulerXyzFromRotation(const Eigen::Matrix3d& rotation);

// Projects a nearly orthonormal matrix onto SO(3) (nearest rotation in Frobenius norm).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace eocal

#endif  // EOCAL_ROTATION_H_
