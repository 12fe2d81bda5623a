#include "eocal/angles.h"

#include <gtest/gtest.h>

#include <random>

namespace eocal {
namespace {

constexpr double kTolerance = 1e-12;

TEST(Angles, NorthClockwiseCardinalDirections) {
  const auto c = AzimuthConvention::kNorthClockwise;
  EXPECT_NEAR((UnitVectorFromAzEl(0, 0, c) - Eigen::Vector3d(0, 1, 0)).norm(), 0, kTolerance);
  EXPECT_NEAR((UnitVectorFromAzEl(90, 0, c) - Eigen::Vector3d(1, 0, 0)).norm(), 0, kTolerance);
  EXPECT_NEAR((UnitVectorFromAzEl(0, 90, c) - Eigen::Vector3d(0, 0, 1)).norm(), 0, kTolerance);
}

TEST(Angles, XCounterClockwiseCardinalDirections) {
  const auto c = AzimuthConvention::kXCounterClockwise;
  EXPECT_NEAR((UnitVectorFromAzEl(0, 0, c) - Eigen::Vector3d(1, 0, 0)).norm(), 0, kTolerance);
  EXPECT_NEAR((UnitVectorFromAzEl(90, 0, c) - Eigen::Vector3d(0, 1, 0)).norm(), 0, kTolerance);
  EXPECT_NEAR((UnitVectorFromAzEl(45, -90, c) - Eigen::Vector3d(0, 0, -1)).norm(), 0, kTolerance);
}

TEST(Angles, RoundTripBothConventions) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> az(0.0, 360.0), el(-89.9, 89.9);
  for (auto c : {AzimuthConvention::kNorthClockwise, AzimuthConvention::kXCounterClockwise}) {
    for (int i = 0; i < 1000; ++i) {
      const double a = az(rng), e = el(rng);
      const Eigen::Vector3d u = UnitVectorFromAzEl(a, e, c);
      EXPECT_NEAR(u.norm(), 1.0, kTolerance);
      const AzEl back = AzElFromVector(3.5 * u, c);
      EXPECT_NEAR(WrapDeg180(back.az_deg - a), 0.0, 1e-9);
      EXPECT_NEAR(back.el_deg, e, 1e-9);
      EXPECT_GE(back.az_deg, 0.0);
      EXPECT_LT(back.az_deg, 360.0);
    }
  }
}

TEST(Angles, ZenithHasFiniteAzimuthAndNinetyElevation) {
  const AzEl z = AzElFromVector(Eigen::Vector3d(0, 0, 2), AzimuthConvention::kNorthClockwise);
  EXPECT_EQ(z.az_deg, 0.0);
  EXPECT_EQ(z.el_deg, 90.0);
}

TEST(Angles, WrapRanges) {
  EXPECT_DOUBLE_EQ(WrapDeg360(-10.0), 350.0);
  EXPECT_DOUBLE_EQ(WrapDeg360(720.0), 0.0);
  EXPECT_LT(WrapDeg360(-1e-17), 360.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(180.0), 180.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(-180.0), 180.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(359.0), -1.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(-359.0), 1.0);
  EXPECT_DOUBLE_EQ(WrapDeg180(540.0), 180.0);
}

TEST(Angles, ConventionNamesParse) {
  AzimuthConvention c;
  ASSERT_TRUE(ParseAzimuthConvention("x_ccw", &c));
  EXPECT_EQ(c, AzimuthConvention::kXCounterClockwise);
  ASSERT_TRUE(ParseAzimuthConvention("north_cw", &c));
  EXPECT_STREQ(AzimuthConventionName(c), "north_cw");
  EXPECT_FALSE(ParseAzimuthConvention("north", &c));
}

}  // namespace
}  // namespace eocal
