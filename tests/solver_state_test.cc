// The tests of lib/src/estimation/solver_state.h (the solver's parameter blocks).
#include "estimation/solver_state.h"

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
#include "estimation/identifiability.h"
#include "estimation/initial_guess.h"
#include "estimation/outlier_refit.h"
#include "estimation/pointing_array.h"
#include "estimation/pointing_cost.h"
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation_fixtures.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

namespace {

TEST(SolverState, RoundTripsACalibrationWithItsTerms) {
  const Calibration c = TruthWithTerms();
  const SolverState s = SolverState::FromCalibration(c);
  EXPECT_TRUE(s.with_terms);
  EXPECT_NEAR(s.d[0], DegToRad(0.05), 1e-15);
  EXPECT_NEAR(s.terms[kCA], 12.0 / kArcsecPerRad, 1e-18);
  EXPECT_NEAR(s.range_terms[1], 30e-6, 1e-18);
  const Calibration back = s.ToCalibration(c.convention);
  EXPECT_LT((back.local_from_gimbal - c.local_from_gimbal).norm(), 1e-14);
  EXPECT_LT((back.translation_in_gimbal - c.translation_in_gimbal).norm(), 1e-15);
  EXPECT_NEAR(back.pitch_offset_deg, 0.05, 1e-15);
  for (int k = 0; k < kNumAxisTerms; ++k)
    EXPECT_NEAR(back.terms.arcsec[k], c.terms.arcsec[k], 1e-12);
  EXPECT_NEAR(back.range_terms.scale_ppm, 30.0, 1e-12);
  // The quaternion rotates like the matrix: R^T X through the residual code's convention.
  const double x[3] = {1.0, 2.0, 3.0};
  double out[3];
  RotateByConjugate(s.q, x, out);
  const Eigen::Vector3d expected = c.local_from_gimbal.transpose() * Eigen::Vector3d(1, 2, 3);
  EXPECT_LT((Eigen::Vector3d(out[0], out[1], out[2]) - expected).norm(), 1e-14);
}

}  // namespace
}  // namespace internal
}  // namespace eocal
