// The tests of eocal/types.h (the enums and their names).
#include "eocal/types.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "eocal/parameters.h"
#include "eocal/simulate.h"
#include "estimation/covariance.h"
#include "estimation/identifiability.h"
#include "estimation/initial_guess.h"
#include "estimation/outlier_refit.h"
#include "estimation/pointing_array.h"
#include "estimation/pointing_cost.h"
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

TEST(Types, EveryNameParsesBackToItsEnum) {
  for (LossType l : {LossType::kNone, LossType::kHuber, LossType::kCauchy, LossType::kSoftL1,
                     LossType::kArctan, LossType::kTukey}) {
    LossType back = LossType::kNone;
    ASSERT_TRUE(ParseLossType(LossTypeName(l), &back));
    EXPECT_EQ(back, l);
    EXPECT_THAT(LossTypeNamesText(), HasSubstr(LossTypeName(l)));
  }
  for (Method m : {Method::kSvd, Method::kPaper, Method::kCeres}) {
    Method back = Method::kSvd;
    ASSERT_TRUE(ParseMethod(MethodName(m), &back));
    EXPECT_EQ(back, m);
  }
  AzimuthConvention c;
  EXPECT_TRUE(ParseAzimuthConvention("x_ccw", &c));
  EXPECT_EQ(c, AzimuthConvention::kXCounterClockwise);
  EXPECT_FALSE(ParseAzimuthConvention("south", &c));
  LossType l;
  EXPECT_FALSE(ParseLossType("Cauchy", &l));
}

}  // namespace internal
}  // namespace eocal
