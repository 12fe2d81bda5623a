// The tests of lib/src/estimation/outlier_refit.h.
#include "estimation/outlier_refit.h"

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

TEST(OutlierRefit, ClassificationFlagsThePlantedOutliers) {
  const Calibration truth = Calibration::FromParameters(
      {0.4, -0.3, 25.0}, Eigen::Vector3d(0.5, 0.2, -0.3), 0.02, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.outlier_fraction = 0.1;
  const SimulatedSurvey survey = Simulate(sim, truth);
  PointingArray obs(survey.observations.size());
  FillPointing(survey.observations, 5, &obs);
  RefineOptions options;
  OutlierClassification summary;
  std::vector<bool> use(obs.size(), true);
  const std::vector<bool> all(obs.size(), true);
  summary.threshold = OutlierThreshold(options, obs, all);
  const int changed = ClassifyOutliers(options, obs, survey.observations.convention,
                                       SolverState::FromCalibration(truth), all, &use, &summary);
  int planted = 0;
  for (size_t i = 0; i < use.size(); ++i) {
    planted += survey.is_outlier[i];
    EXPECT_EQ(!use[i], static_cast<bool>(survey.is_outlier[i])) << i;
  }
  EXPECT_EQ(changed, planted);
  EXPECT_EQ(summary.num_outliers, planted);
  // At the truth the inliers' whitened residuals are unit normal: the robust scale is about 1.
  EXPECT_NEAR(summary.robust_scale, 1.0, 0.15);
}

// The classification after a refit takes the inliers' residuals from what the refit's passes
// noted: the same largest components and robust scale as a full RobustScale() pass, bit for bit;
// blocks whose record is stale (another epoch, another point) are evaluated again.
TEST(OutlierRefit, RecordedResidualsEqualAFullPass) {
  const Calibration truth = Calibration::FromParameters(
      {0.4, -0.3, 25.0}, Eigen::Vector3d(0.5, 0.2, -0.3), 0.02, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 6000;  // several blocks of observations_per_block, a sample stride of 1
  sim.outlier_fraction = 0.1;
  const SimulatedSurvey survey = Simulate(sim, truth);
  PointingArray obs(survey.observations.size());
  FillPointing(survey.observations, 5, &obs);
  const AzimuthConvention c = survey.observations.convention;
  RefineOptions options;
  options.observations_per_block = 500;
  const ProblemBuilder builder(options, obs, c, false);
  std::vector<bool> use(obs.size());
  for (size_t i = 0; i < use.size(); ++i) use[i] = !survey.is_outlier[i];
  std::vector<double> noted(obs.size(), -1.0);
  auto record = std::make_shared<ResidualRecord>(&noted, static_cast<int>(obs.size()));
  // From a start off the solution: a full step, then a negligible one served by the cache, so
  // that the solve ends where its passes last noted the inliers.
  Calibration start = truth;
  start.translation_in_gimbal += Eigen::Vector3d(0.01, -0.02, 0.01);
  start.pitch_offset_deg += 0.002;
  SolverState state = SolverState::FromCalibration(start);
  SolveLog log;
  const std::unique_ptr<ceres::Problem> problem =
      builder.BuildAndSolve(&state, use, nullptr, &log, false, record);
  std::vector<double> full;
  const double expected = RobustScale(obs, c, state, 2, &full);
  EXPECT_EQ(RobustScaleFromRecord(obs, c, state, *problem, 2, record.get()), expected);
  EXPECT_EQ(noted, full);
  // A solve's last candidate may be evaluated and rejected: the solve ends at the point before.
  // What the passes noted there stays in the other slot, and each slot is read where its values
  // are: round 0, a pass at another point fills the other slot; round 1, one more point evicts
  // the solution from the cache and a pass at it notes it in the other slot.
  const SolverState solution = state;
  const auto evaluate_at = [&](double dx) {
    state = solution;
    state.t[0] += dx;
    double cost = 0.0;
    ASSERT_TRUE(
        problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr));
    state = solution;
  };
  const auto slots = [&] {
    std::vector<ceres::ResidualBlockId> blocks;
    problem->GetResidualBlocks(&blocks);
    std::vector<int> out;
    for (ceres::ResidualBlockId id : blocks)
      out.push_back(
          dynamic_cast<const BatchedPointingCost*>(problem->GetCostFunctionForResidualBlock(id))
              ->RecordedSlotAt(state));
    return out;
  };
  std::vector<int> slots_of_round[2];
  for (int round = 0; round < 2; ++round) {
    if (round == 0) {
      evaluate_at(1e-3);
    } else {
      evaluate_at(2e-3), evaluate_at(0.0);
    }
    slots_of_round[round] = slots();
    // Slot 0 is `noted` itself: in the round where a block's solution is in slot 1, its slot 0
    // holds the other point's values, which the classification must replace.
    EXPECT_EQ(RobustScaleFromRecord(obs, c, state, *problem, 2, record.get()), expected);
    EXPECT_EQ(noted, full);
  }
  ASSERT_EQ(slots_of_round[0].size(), slots_of_round[1].size());
  for (size_t b = 0; b < slots_of_round[0].size(); ++b) {
    EXPECT_GE(slots_of_round[0][b], 0);
    EXPECT_EQ(slots_of_round[0][b] + slots_of_round[1][b], 1) << b;
  }
  // The inliers are taken from the record (either slot), not evaluated again: marks left in it
  // stay, and the outliers are evaluated.
  for (size_t i = 0; i < obs.size(); ++i) noted[i] = record->largest_1[i] = -5.0;
  (void)RobustScaleFromRecord(obs, c, state, *problem, 1, record.get());
  for (size_t i = 0; i < obs.size(); ++i) EXPECT_EQ(noted[i], use[i] ? -5.0 : full[i]) << i;
  noted = full;
  // After the epoch moves on (the classification normalized the record in place), nothing is
  // taken from it: a scrambled record is rewritten whole.
  ++record->epoch;
  std::fill(noted.begin(), noted.end(), 123.0);
  for (float& v : record->sample)
    if (!std::isnan(v)) v = 7.0f;
  std::fill_n(record->sample_1.get(), record->sample_size, 7.0f);
  EXPECT_EQ(RobustScaleFromRecord(obs, c, state, *problem, 2, record.get()), expected);
  EXPECT_EQ(noted, full);
  // At another point than the one noted, every observation is evaluated there.
  SolverState moved = state;
  moved.t[0] += 1e-3;
  std::vector<double> at_moved;
  const double expected_moved = RobustScale(obs, c, moved, 1, &at_moved);
  EXPECT_EQ(RobustScaleFromRecord(obs, c, moved, *problem, 1, record.get()), expected_moved);
  EXPECT_EQ(noted, at_moved);
}

}  // namespace internal
}  // namespace eocal
