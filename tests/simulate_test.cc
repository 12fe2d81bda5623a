// The tests of eocal/simulate.h, checked against an expectation computed independently.
#include "eocal/simulate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "eocal/calibrate.h"
#include "eocal/compare.h"
#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/design.h"
#include "eocal/residuals.h"
#include "test_support.h"

namespace eocal {

TEST(Simulate, NoiseFreeSurveyHasZeroResidualsAndTheAskedOutliers) {
  const Calibration truth = Calibration::FromParameters(
      {0.5, -0.3, 20.0}, Eigen::Vector3d(1.0, 2.0, -0.5), 0.1, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 200;
  sim.angle_noise_arcsec = 0.0;
  sim.range_noise = 0.0;
  const SimulatedSurvey clean = Simulate(sim, truth);
  ASSERT_EQ(clean.observations.size(), 200);
  ResidualStatistics stats;
  ComputeResiduals(truth, clean.observations, &stats);
  EXPECT_LT(stats.sky_rms_arcsec, 1e-6);
  for (const Observation& o : clean.observations.observations) {
    EXPECT_GE(o.target_in_local.norm(), 300.0 - 1e-6);
    EXPECT_LE(o.target_in_local.norm(), 5000.0 + 1e-6);
  }
  sim.outlier_fraction = 0.25;
  const SimulatedSurvey dirty = Simulate(sim, truth);
  const int flagged =
      static_cast<int>(std::count(dirty.is_outlier.begin(), dirty.is_outlier.end(), true));
  EXPECT_NEAR(flagged, 50, 15);
  // The same seed gives the same survey.
  const SimulatedSurvey again = Simulate(sim, truth);
  EXPECT_EQ(again.observations.observations[7].gimbal_az_deg,
            dirty.observations.observations[7].gimbal_az_deg);
}

}  // namespace eocal

namespace eocal {
namespace {

// The fraction of simulated surveys whose global test (alpha 0.05) accepts the least-squares fit
// at the sigmas they were simulated with, elevations to 80 deg (where cos E is 0.17).
double GlobalTestAcceptance(bool angle_noise_on_sky, int num_surveys) {
  const Calibration truth = Calibration::FromParameters(
      {0.2, -0.1, 30.0}, Eigen::Vector3d(0.3, -0.2, 0.1), 0.05, AzimuthConvention::kNorthClockwise);
  RefineOptions options;
  options.loss = LossType::kNone;
  options.sigma_arcsec = 5.0;
  options.sigma_range = 0.3;
  options.compute_residuals = false;
  int accepted = 0;
  for (int k = 0; k < num_surveys; ++k) {
    SimulationOptions sim;
    sim.num_targets = 40;
    sim.max_el_deg = 80.0;
    sim.angle_noise_arcsec = 5.0;
    sim.range_noise = 0.3;
    sim.angle_noise_on_sky = angle_noise_on_sky;
    sim.seed = 1000 + k;
    RefineResult result;
    RefineSummary summary;
    Refine(options, Simulate(sim, truth).observations, &result, &summary);
    accepted += summary.global_test.accepted;
  }
  return static_cast<double>(accepted) / num_surveys;
}

// simulate's --angle_noise_arcsec is on the sky, as calibrate's --sigma_arcsec: the global test
// accepts 95% of its surveys (1000 surveys: the binomial sigma is 0.7%). The old rule (the same
// noise on both encoders) makes the azimuth's sky noise smaller by cos E and the test rejects
// far more often than 5%.
TEST(Simulate, GlobalTestAcceptsNinetyFivePercentOfItsOwnSurveys) {
  EXPECT_NEAR(GlobalTestAcceptance(true, 1000), 0.95, 0.02);
  EXPECT_LT(GlobalTestAcceptance(false, 200), 0.85);
}

}  // namespace
}  // namespace eocal
