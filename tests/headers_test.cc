// The public headers that have no suite of their own: design.h, compare.h, residuals.h,
// simulate.h and csv_writer.h, each checked against an expectation computed independently.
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
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {
namespace {

// n stars on the horizon (directions), identity calibration: the yaw moves every azimuth by the
// same angle, so its Fisher information is n (rad per deg / sigma_rad)^2 per deg^2; d moves every
// elevation the same way, with the same information; the translation has none.
ObservationSet HorizonStars(int n) {
  ObservationSet set;
  for (int i = 0; i < n; ++i) {
    Observation o;
    o.gimbal_az_deg = 360.0 * i / n;
    o.gimbal_el_deg = 0.0;
    o.target_in_local = UnitVectorFromAzEl(o.gimbal_az_deg, 0.0, set.convention);
    o.reference_is_direction = true;
    set.observations.push_back(o);
  }
  return set;
}

TEST(Design, FisherInformationMatchesTheClosedFormForStarsOnTheHorizon) {
  const ObservationSet set = HorizonStars(36);
  MeasurementSigmas sigmas;
  sigmas.angle_arcsec = 2.0;
  const auto info = FisherInformation(sigmas, set, Calibration());
  const double per_obs = std::pow(kRadPerDeg / (2.0 / kArcsecPerRad), 2);
  EXPECT_NEAR(info(kYaw, kYaw), 36 * per_obs, 1e-4 * 36 * per_obs);
  EXPECT_NEAR(info(kPitchOffset, kPitchOffset), 36 * per_obs, 1e-4 * 36 * per_obs);
  for (int k = kTx; k <= kTz; ++k) EXPECT_NEAR(info(k, k), 0.0, 1e-6) << ParameterName(k);
  // Halving the sigma quadruples the information.
  sigmas.angle_arcsec = 1.0;
  EXPECT_NEAR(FisherInformation(sigmas, set, Calibration())(kYaw, kYaw), 4 * info(kYaw, kYaw),
              1e-4 * info(kYaw, kYaw));
}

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

TEST(Residuals, AKnownReferenceErrorShowsAsItsResidual) {
  const Calibration c = Calibration::FromParameters({0.0, 0.0, 0.0}, Eigen::Vector3d::Zero(), 0.0,
                                                    AzimuthConvention::kNorthClockwise);
  ObservationSet set;
  const double az_err_deg = 2.0 / 3600, el_err_deg = -3.0 / 3600;
  for (double el : {0.0, 30.0, 60.0}) {
    Observation o;
    o.gimbal_az_deg = 100.0;
    o.gimbal_el_deg = el;
    o.gimbal_range = 1000.0;
    o.target_in_local = 1000.0 * UnitVectorFromAzEl(100.0 + az_err_deg, el + el_err_deg,
                                                    AzimuthConvention::kNorthClockwise);
    set.Add(o, "e" + std::to_string(static_cast<int>(el)));
  }
  ResidualStatistics stats;
  const std::vector<ObservationResidual> res = ComputeResiduals(c, set, &stats);
  ASSERT_EQ(res.size(), 3u);
  double sky2 = 0.0;
  for (size_t i = 0; i < res.size(); ++i) {
    EXPECT_NEAR(res[i].az_deg, az_err_deg, 1e-9);
    EXPECT_NEAR(res[i].el_deg, el_err_deg, 1e-9);
    EXPECT_NEAR(res[i].range, 0.0, 1e-6);
    const double cos_el = std::cos(DegToRad(set.observations[i].gimbal_el_deg + el_err_deg));
    sky2 += std::pow(2.0 * cos_el, 2) + 9.0;
  }
  EXPECT_NEAR(stats.rms_az_deg, az_err_deg, 1e-9);
  EXPECT_NEAR(stats.sky_rms_arcsec, std::sqrt(sky2 / 3), 1e-4);
  EXPECT_NEAR(stats.mean_el_deg, el_err_deg, 1e-9);
}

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

TEST(CsvWriter, WrittenSurveysReadBackToTheSameObservations) {
  const Calibration truth = Calibration::FromParameters(
      {0.5, -0.3, 20.0}, Eigen::Vector3d(1.0, 2.0, -0.5), 0.1, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 30;
  ObservationSet set = Simulate(sim, truth).observations;
  set.ids.Set(0, "with,comma \"quoted\"");
  set.observations[1].weight = 2.5;
  set.observations[2].gimbal_range = std::nan("");
  const std::string path = eocal_test::TempDir() + "/w.csv";
  CsvWriteOptions write;
  write.comment = "written by the test";
  WriteObservationsCsv(path, set, write);
  const ObservationSet back = ReadObservationsCsv(path, CsvReadOptions());
  ASSERT_EQ(back.size(), set.size());
  for (int i = 0; i < set.size(); ++i) {
    const Observation &a = set.observations[i], &b = back.observations[i];
    EXPECT_EQ(set.id(i), back.id(i));
    EXPECT_NEAR(a.gimbal_az_deg, b.gimbal_az_deg, 1e-9);
    EXPECT_NEAR(a.gimbal_el_deg, b.gimbal_el_deg, 1e-9);
    EXPECT_EQ(a.has_gimbal_range(), b.has_gimbal_range());
    if (a.has_gimbal_range()) {
      EXPECT_NEAR(a.gimbal_range, b.gimbal_range, 1e-6);
    }
    EXPECT_LT((a.target_in_local - b.target_in_local).norm(), 1e-5);
    EXPECT_DOUBLE_EQ(a.weight, b.weight);
  }
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// The library's defaults are the CLI's: Calibrate() with default options on a survey with 15%
// gross outliers is the robust refinement; a plain least-squares fit of it is not called usable.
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

}  // namespace
}  // namespace eocal
