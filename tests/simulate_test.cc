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
