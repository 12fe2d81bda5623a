// The tests of lib/src/estimation/covariance.h.
#include "estimation/covariance.h"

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
#include "eocal/types.h"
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

TEST(Covariance, TangentMapsToTheReportedParameters) {
  // At the identity a tangent step delta about local x/y/z (Ceres' quaternion manifold:
  // q <- [cos |delta|, sin |delta| delta/|delta|] q, a rotation by 2 |delta|) changes
  // roll/pitch/yaw by 2 rad per unit; the translation maps 1:1, the pitch offset rad -> deg.
  SolverState state;
  RefineOptions options;
  PointingArray obs(0);
  const ProblemBuilder builder(options, obs, AzimuthConvention::kNorthClockwise, false);
  const Tangent t = builder.FreeTangent(&state);
  const Eigen::MatrixXd g = TangentToParameters(state, t, AzimuthConvention::kNorthClockwise);
  ASSERT_EQ(g.cols(), 7);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(7, 7);
  expected.block<3, 3>(0, 0) = 2 * kDegPerRad * Eigen::Matrix3d::Identity();
  expected.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity();
  expected(6, 6) = kDegPerRad;
  EXPECT_LT((g - expected).norm(), 1e-5);
}

}  // namespace internal
}  // namespace eocal
