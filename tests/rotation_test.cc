#include "eocal/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "test_support.h"

namespace eocal {
namespace {

constexpr double kTolerance = 1e-12;

TEST(Rotation, ElementaryRotationsAreRightHanded) {
  // Rz(90) takes x to y.
  EXPECT_NEAR((RotationZ(90) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0,
              kTolerance);
  EXPECT_NEAR((RotationX(90) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0,
              kTolerance);
  EXPECT_NEAR((RotationY(90) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0,
              kTolerance);
}

TEST(Rotation, EulerIsExtrinsicXyz) {
  const EulerXyzDeg e{10.0, -20.0, 30.0};
  const Eigen::Matrix3d expected = RotationZ(30.0) * RotationY(-20.0) * RotationX(10.0);
  EXPECT_NEAR((RotationFromEulerXyz(e) - expected).norm(), 0, kTolerance);
}

TEST(Rotation, EulerRoundTripRandomRotations) {
  std::mt19937 rng(11);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Matrix3d r = eocal_test::RandomRotation(&rng);
    const EulerXyzDeg e = EulerXyzFromRotation(r);
    EXPECT_LE(std::abs(e.pitch_deg), 90.0);
    EXPECT_NEAR((RotationFromEulerXyz(e) - r).norm(), 0, 1e-12);
  }
}

TEST(Rotation, EulerAnglesRecoveredInsideTheirRanges) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> a(-179.0, 179.0), p(-89.0, 89.0);
  for (int i = 0; i < 500; ++i) {
    const EulerXyzDeg e{a(rng), p(rng), a(rng)};
    const EulerXyzDeg back = EulerXyzFromRotation(RotationFromEulerXyz(e));
    EXPECT_NEAR(back.roll_deg, e.roll_deg, 1e-9);
    EXPECT_NEAR(back.pitch_deg, e.pitch_deg, 1e-9);
    EXPECT_NEAR(back.yaw_deg, e.yaw_deg, 1e-9);
  }
}

TEST(Rotation, GimbalLockPitchPlusMinus90RoundTrips) {
  for (double pitch : {90.0, -90.0}) {
    const EulerXyzDeg e{25.0, pitch, -40.0};
    const Eigen::Matrix3d r = RotationFromEulerXyz(e);
    const EulerXyzDeg back = EulerXyzFromRotation(r);
    EXPECT_NEAR(back.pitch_deg, pitch, 1e-6);
    EXPECT_EQ(back.roll_deg, 0.0);
    EXPECT_TRUE(std::isfinite(back.yaw_deg));
    EXPECT_NEAR((RotationFromEulerXyz(back) - r).norm(), 0, 1e-12);
  }
}

TEST(Rotation, NearestRotationRemovesRounding) {
  Eigen::Matrix3d r = RotationFromEulerXyz({1.0, 2.0, 3.0});
  Eigen::Matrix3d noisy = r;
  noisy(0, 1) += 1e-7;
  const Eigen::Matrix3d fixed = NearestRotation(noisy);
  EXPECT_NEAR((fixed.transpose() * fixed - Eigen::Matrix3d::Identity()).norm(), 0, 1e-14);
  EXPECT_NEAR(fixed.determinant(), 1.0, 1e-14);
  EXPECT_LT((fixed - r).norm(), 1e-7);
}

}  // namespace
}  // namespace eocal
