#include "eocal/calibration.h"

namespace eocal {

const char* ParameterName(int index) {
  static const char* const kNames[kNumParameters] = {"roll", "pitch", "yaw",         "tx",
                                                     "ty",   "tz",    "pitch_offset"};
  return (index >= 0 && index < kNumParameters) ? kNames[index] : "?";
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

Eigen::Vector3d PointInGimbal(const Calibration& c, const GimbalReading& reading) {
  return reading.range *
         UnitVectorFromAzEl(reading.az_deg, reading.el_deg + c.pitch_offset_deg, c.convention);
}

Eigen::Vector3d TargetInLocal(const Calibration& c, const GimbalReading& reading) {
  return c.local_from_gimbal * (PointInGimbal(c, reading) + c.translation_in_gimbal);
}

Eigen::Vector3d DirectionInLocal(const Calibration& c, double az_deg, double el_deg) {
  return c.local_from_gimbal *
         UnitVectorFromAzEl(az_deg, el_deg + c.pitch_offset_deg, c.convention);
}

namespace {

GimbalReading CommandForPointInGimbal(const Calibration& c, const Eigen::Vector3d& p,
                                      double range) {
  const AzEl azel = AzElFromVector(p, c.convention);
  GimbalReading cmd;
  cmd.az_deg = azel.az_deg;
  cmd.el_deg = azel.el_deg - c.pitch_offset_deg;
  cmd.range = range;
  return cmd;
}

}  // namespace

GimbalReading GimbalCommandForTarget(const Calibration& c, const Eigen::Vector3d& target_in_local) {
  const Eigen::Vector3d p =
      c.local_from_gimbal.transpose() * target_in_local - c.translation_in_gimbal;
  return CommandForPointInGimbal(c, p, p.norm());
}

GimbalReading GimbalCommandForDirection(const Calibration& c,
                                        const Eigen::Vector3d& direction_in_local) {
  return CommandForPointInGimbal(c, c.local_from_gimbal.transpose() * direction_in_local, 0.0);
}

}  // namespace eocal
