// The tests of eocal/compare.h, checked against an expectation computed independently.
#include "eocal/compare.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "eocal/calibrate.h"
#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/design.h"
#include "eocal/residuals.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {

TEST(Compare, LeastSquaresCostIsZeroAtTheTruthAndCountsTheTerms) {
  Calibration truth = Calibration::FromParameters({0.1, 0.2, 5.0}, Eigen::Vector3d(0.3, 0.1, 0.2),
                                                  0.04, AzimuthConvention::kNorthClockwise);
  truth.terms.arcsec[kCA] = 30.0;
  SimulationOptions sim;
  sim.num_targets = 40;
  sim.angle_noise_arcsec = 0.0;
  sim.range_noise = 0.0;
  const SimulatedSurvey survey = Simulate(sim, truth);
  RefineOptions options;
  options.sigma_arcsec = 1.0;
  EXPECT_NEAR(LeastSquaresCost(options, survey.observations, truth), 0.0, 1e-12);
  // Without the CA term each observation is off by about CA sec E in azimuth (x cos E on the
  // sky): the cost is 0.5 sum (30 arcsec / 1 arcsec)^2, to first order.
  Calibration no_terms = truth;
  no_terms.terms = AxisTerms();
  const double cost = LeastSquaresCost(options, survey.observations, no_terms);
  EXPECT_NEAR(cost, 0.5 * 40 * 30.0 * 30.0, 0.05 * 0.5 * 40 * 30.0 * 30.0);
}

}  // namespace eocal
