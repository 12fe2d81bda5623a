// The tests of lib/src/estimation/initial_guess.h.
#include "estimation/initial_guess.h"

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
#include "estimation/outlier_refit.h"
#include "estimation/pointing_array.h"
#include "estimation/pointing_cost.h"
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "estimation_fixtures.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

TEST(InitialGuess, ClosedFormIsExactOnCleanDataAndRobustAgainstOutliers) {
  const Calibration truth = Calibration::FromParameters(
      {0.4, -0.3, 25.0}, Eigen::Vector3d(0.5, 0.2, -0.3), 0.0, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 100;
  sim.angle_noise_arcsec = 0.0;
  sim.range_noise = 0.0;
  const SimulatedSurvey clean = Simulate(sim, truth);
  RefineOptions options;
  options.loss = LossType::kNone;  // the plain closed form first
  std::string description;
  PointingArray clean_obs(clean.observations.size());
  FillPointing(clean.observations, 5, &clean_obs);
  const Calibration guess =
      ComputeInitialGuess(options, clean.observations, clean_obs,
                          WeightNormalization(clean.observations), &description);
  EXPECT_LT((guess.local_from_gimbal - truth.local_from_gimbal).norm(), 1e-9);
  EXPECT_LT((guess.translation_in_gimbal - truth.translation_in_gimbal).norm(), 1e-6);
  EXPECT_THAT(description, HasSubstr("laser ranges"));
  // 20% gross outliers of up to 2 deg: the plain closed form is pulled away, the reweighted one
  // stays within a few arcsec of the truth.
  sim.outlier_fraction = 0.2;
  sim.outlier_size_deg = 2.0;
  sim.angle_noise_arcsec = 2.0;
  const SimulatedSurvey dirty = Simulate(sim, truth);
  PointingArray obs(dirty.observations.size());
  FillPointing(dirty.observations, 2, &obs);
  const double scale = WeightNormalization(dirty.observations);
  const Calibration plain =
      ComputeInitialGuess(options, dirty.observations, obs, scale, &description);
  options.loss = LossType::kCauchy;
  const Calibration robust =
      ComputeInitialGuess(options, dirty.observations, obs, scale, &description);
  EXPECT_THAT(description, HasSubstr("reweighted"));
  const double plain_error =
      RadToDeg(Eigen::AngleAxisd(plain.local_from_gimbal.transpose() * truth.local_from_gimbal)
                   .angle()) *
      3600;
  const double robust_error =
      RadToDeg(Eigen::AngleAxisd(robust.local_from_gimbal.transpose() * truth.local_from_gimbal)
                   .angle()) *
      3600;
  EXPECT_LT(robust_error, 10.0);
  EXPECT_LT(robust_error * 5, plain_error);
}

}  // namespace internal
}  // namespace eocal
