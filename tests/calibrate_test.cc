// The tests of eocal/calibrate.h, checked against an expectation computed independently.
#include "eocal/calibrate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "eocal/compare.h"
#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/design.h"
#include "eocal/residuals.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {

TEST(Calibrate, DefaultOptionsAreTheRobustRefinementAndAPulledFitIsNotUsable) {
  const Calibration truth =
      Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25), -0.05,
                                  AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.outlier_fraction = 0.15;
  const SimulatedSurvey survey = Simulate(sim, truth);
  CalibrateOptions options;
  EXPECT_EQ(options.method, Method::kCeres);
  EXPECT_EQ(options.refine.loss, LossType::kCauchy);
  CalibrationRecord record;
  CalibrateSummary summary;
  Calibrate(options, survey.observations, &record, &summary);
  EXPECT_TRUE(summary.usable) << summary.full;
  EXPECT_LT(record.sky_rms_arcsec, 10.0);  // 5 arcsec per axis on the inliers
  options.refine.loss = LossType::kNone;
  Calibrate(options, survey.observations, &record, &summary);
  EXPECT_FALSE(summary.usable);
  EXPECT_GT(record.sky_rms_arcsec, 100.0);
  EXPECT_NE(summary.full.find("far from normal"), std::string::npos) << summary.full;
}

}  // namespace eocal
