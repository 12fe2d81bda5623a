#include "eocal/calibration.h"

#include <gtest/gtest.h>

#include <random>

#include "test_support.h"

namespace eocal {
namespace {

TEST(Calibration, ForwardThenInverseIsIdentity) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> az(0, 360), el(-80, 80), range(1, 5000), t(-2, 2);
  for (auto conv : {AzimuthConvention::kNorthClockwise, AzimuthConvention::kXCounterClockwise}) {
    for (int i = 0; i < 500; ++i) {
      Calibration c;
      c.local_from_gimbal = eocal_test::RandomRotation(&rng);
      c.translation_in_gimbal = Eigen::Vector3d(t(rng), t(rng), t(rng));
      c.pitch_offset_deg = t(rng);
      c.convention = conv;
      const GimbalReading reading{az(rng), el(rng), range(rng) + 10.0};
      const Eigen::Vector3d x = TargetInLocal(c, reading);
      const GimbalReading back = GimbalCommandForTarget(c, x);
      EXPECT_NEAR(WrapDeg180(back.az_deg - reading.az_deg), 0, 1e-9);
      EXPECT_NEAR(back.el_deg, reading.el_deg, 1e-9);
      EXPECT_NEAR(back.range, reading.range, 1e-9 * reading.range);
    }
  }
}

TEST(Calibration, ModelMatchesDefinition) {
  // X = R (rho u(a, e + d) + T), written out by hand.
  const Calibration c = Calibration::FromParameters(
      {1.0, -2.0, 30.0}, Eigen::Vector3d(0.1, 0.2, 0.3), 0.5, AzimuthConvention::kNorthClockwise);
  const double a = DegToRad(40.0), e = DegToRad(10.0 + 0.5), rho = 100.0;
  const Eigen::Vector3d u(std::cos(e) * std::sin(a), std::cos(e) * std::cos(a), std::sin(e));
  const Eigen::Vector3d expected = RotationZ(30.0) * RotationY(-2.0) * RotationX(1.0) *
                                   (rho * u + Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_NEAR((TargetInLocal(c, {40.0, 10.0, rho}) - expected).norm(), 0, 1e-12);
}

TEST(Calibration, DirectionsIgnoreTranslation) {
  Calibration c = Calibration::FromParameters({0.3, 0.2, 10.0}, Eigen::Vector3d(5, 5, 5), 0.1,
                                              AzimuthConvention::kNorthClockwise);
  const Eigen::Vector3d d = DirectionInLocal(c, 100.0, 20.0);
  const GimbalReading back = GimbalCommandForDirection(c, d);
  EXPECT_NEAR(back.az_deg, 100.0, 1e-9);
  EXPECT_NEAR(back.el_deg, 20.0, 1e-9);
}

TEST(Calibration, InverseEulerComesFromTransposeNotNegation) {
  // The paper's example: R = Rx(-0.4) Ry(-0.5) Rz(-6): R^T has X-Y-Z angles (0.4, 0.5, 6).
  Calibration c;
  c.local_from_gimbal = RotationX(-0.4) * RotationY(-0.5) * RotationZ(-6.0);
  const EulerXyzDeg e = c.Euler();
  const EulerXyzDeg inv = c.InverseEuler();
  EXPECT_NEAR(inv.roll_deg, 0.4, 1e-12);
  EXPECT_NEAR(inv.pitch_deg, 0.5, 1e-12);
  EXPECT_NEAR(inv.yaw_deg, 6.0, 1e-12);
  // method.md: they differ from the negated angles by (0.054439, 0.039062, 0.003371) deg.
  EXPECT_NEAR(inv.roll_deg + e.roll_deg, 0.054439, 1e-6);
  EXPECT_NEAR(inv.pitch_deg + e.pitch_deg, -0.039062, 1e-6);
  EXPECT_NEAR(inv.yaw_deg + e.yaw_deg, 0.003371, 1e-6);
}

TEST(Calibration, ParameterVectorOrder) {
  const Calibration c = Calibration::FromParameters({1, 2, 3}, Eigen::Vector3d(4, 5, 6), 7,
                                                    AzimuthConvention::kNorthClockwise);
  const auto v = c.ParameterVector();
  for (int k = 0; k < kNumParameters; ++k) EXPECT_NEAR(v[k], k + 1.0, 1e-12) << ParameterName(k);
}

}  // namespace
}  // namespace eocal
