// The tests of lib/src/estimation/identifiability.h (the null space of plain matrices).
#include "estimation/identifiability.h"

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
#include "estimation/covariance.h"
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

TEST(Identifiability, FindsTheNullSpaceOfAPlainMatrix) {
  // Three coordinates; the second and third always act together (equal columns): one null
  // direction (0, 1, -1) / sqrt 2, rank 2.
  Eigen::MatrixXd j(5, 3);
  j << 1, 2, 2, 0, 1, 1, 3, -1, -1, 1, 0, 0, 2, 5, 5;
  const IdentifiabilityAnalysis a =
      AnalyzeIdentifiability(j.transpose() * j, {"a", "b", "c"}, 1e-8);
  EXPECT_EQ(a.rank, 2);
  ASSERT_EQ(a.null_vectors.size(), 1u);
  EXPECT_NEAR(std::abs(a.null_vectors[0][1]), std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(a.null_vectors[0][1] + a.null_vectors[0][2], 0.0, 1e-9);
  EXPECT_NEAR(a.null_vectors[0][0], 0.0, 1e-9);
  ASSERT_EQ(a.undetermined.size(), 1u);
  EXPECT_THAT(a.undetermined[0], HasSubstr(" b"));
  EXPECT_THAT(a.undetermined[0], HasSubstr(" c"));
  EXPECT_THAT(a.undetermined[0], ::testing::Not(HasSubstr(" a")));
  EXPECT_TRUE(a.IsCoordinateDetermined(0));
  EXPECT_FALSE(a.IsCoordinateDetermined(1));
  EXPECT_TRUE(a.IsEstimable(Eigen::Vector3d(0, 1, 1)));   // b + c is determined
  EXPECT_FALSE(a.IsEstimable(Eigen::Vector3d(0, 1, 0)));  // b alone is not
}

TEST(Identifiability, ScalesColumnsAndFlagsWeakCombinations) {
  // Full rank but badly scaled columns (1e6 apart) are fine after scaling.
  Eigen::Matrix2d n;
  n << 1e12, 0, 0, 1;
  EXPECT_EQ(AnalyzeIdentifiability(n, {"big", "small"}, 1e-8).rank, 2);
  // Two nearly parallel columns: determined, but weakly (relative singular value ~1e-5).
  Eigen::MatrixXd j(3, 2);
  j << 1, 1, 1, 1 + 2e-5, 1, 1;
  const IdentifiabilityAnalysis a = AnalyzeIdentifiability(j.transpose() * j, {"x", "y"}, 1e-8);
  EXPECT_EQ(a.rank, 2);
  ASSERT_EQ(a.weak_singular_values.size(), 1u);
  EXPECT_LT(a.weak_singular_values[0], 1e-4);
  // An all-zero column is a null direction of its own.
  Eigen::Matrix2d z;
  z << 4, 0, 0, 0;
  const IdentifiabilityAnalysis b = AnalyzeIdentifiability(z, {"x", "dead"}, 1e-8);
  EXPECT_EQ(b.rank, 1);
  EXPECT_FALSE(b.IsCoordinateDetermined(1));
}

}  // namespace internal
}  // namespace eocal
