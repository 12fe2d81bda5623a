#include "eocal/refine.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "eocal/csv_reader.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {
namespace {

// The one-sigma of a fitted term (in its unit), or empty.
std::optional<double> TermSigma(const RefineResult& result, int term) {
  const TermEstimate* t = FindTermEstimate(result.terms, term);
  return t ? t->sigma.value : std::nullopt;
}

using ::testing::HasSubstr;
using ::testing::Not;

Calibration Truth(AzimuthConvention c = AzimuthConvention::kNorthClockwise) {
  return Calibration::FromParameters({0.12, -0.31, 23.4}, Eigen::Vector3d(0.35, -0.22, 0.41), -0.27,
                                     c);
}

// Largest error of the 7 parameters: angles in deg, translation in length units.
Eigen::Matrix<double, 7, 1> Errors(const Calibration& est, const Calibration& truth) {
  Eigen::Matrix<double, 7, 1> e = est.ParameterVector() - truth.ParameterVector();
  for (int k = 0; k < 3; ++k) e[k] = WrapDeg180(e[k]);
  return e;
}

ObservationSet PaperExample() {
  CsvReadOptions read;
  read.convention = AzimuthConvention::kXCounterClockwise;
  return ReadObservationsCsv(eocal_test::DataPath("paper_example.csv"), read);
}

TEST(Refine, NoiseFreeRecoveryFromTheClosedFormGuess) {
  for (bool ranges : {true, false}) {
    SimulationOptions sim;
    sim.num_targets = 40;
    sim.angle_noise_arcsec = 0.0;
    sim.range_noise = 0.0;
    sim.min_range = 50.0;
    sim.max_range = 2000.0;
    sim.gimbal_ranges = ranges;
    const SimulatedSurvey survey = Simulate(sim, Truth());
    RefineOptions options;
    RefineResult result;
    RefineSummary summary;
    Refine(options, survey.observations, &result, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
    const auto e = Errors(result.calibration, survey.truth);
    for (int k = 0; k < 7; ++k)
      EXPECT_NEAR(e[k], 0.0, 1e-9) << ParameterName(k) << " ranges " << ranges;
    EXPECT_EQ(summary.num_outliers, 0);
    // The initial guess says which gimbal points it used.
    EXPECT_THAT(summary.initial_guess,
                testing::HasSubstr(ranges ? "(laser ranges)" : "(reference ranges as proxies"));
  }
}

TEST(Refine, PaperExampleWithRangesIsRecoveredExactly) {
  RefineOptions options;
  RefineResult result;
  RefineSummary summary;
  Refine(options, PaperExample(), &result, &summary);
  EXPECT_TRUE(summary.IsFullyDetermined()) << summary.FullReport();
  const EulerXyzDeg e = result.calibration.Euler();
  EXPECT_NEAR(e.roll_deg, -0.3455606, 1e-7);
  EXPECT_NEAR(e.pitch_deg, -0.5390615, 1e-7);
  EXPECT_NEAR(e.yaw_deg, -5.9966290, 1e-7);
  EXPECT_NEAR(result.calibration.pitch_offset_deg, -0.3, 1e-10);
  EXPECT_NEAR((result.calibration.translation_in_gimbal - Eigen::Vector3d(-0.1, -0.2, -0.3)).norm(),
              0, 1e-10);
}

TEST(Refine, PaperExampleWithoutRangesIsReportedAsNotIdentifiable) {
  RefineOptions options;
  options.use_ranges = false;
  RefineResult result;
  RefineSummary summary;
  Refine(options, PaperExample(), &result, &summary);
  EXPECT_FALSE(summary.IsFullyDetermined());
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_EQ(summary.num_residuals, 6);
  EXPECT_EQ(summary.rank, 6);
  EXPECT_EQ(summary.num_free_parameters, 7);
  ASSERT_EQ(summary.undetermined.size(), 1u);
  EXPECT_THAT(summary.undetermined[0], HasSubstr("pitch_offset"));
  EXPECT_FALSE(result.sigma[kPitchOffset].has_value());
  EXPECT_THAT(result.sigma_reason[kPitchOffset], HasSubstr("not determined"));
  EXPECT_THAT(summary.FullReport(), HasSubstr("undetermined"));
}

TEST(Refine, DirectionsOnlyLeaveTheTranslationUndetermined) {
  SimulationOptions sim;
  sim.num_targets = 30;
  sim.reference_ranges = false;
  sim.gimbal_ranges = false;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  RefineOptions options;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  for (int k = kTx; k <= kTz; ++k) {
    EXPECT_FALSE(result.sigma[k].has_value());
    EXPECT_THAT(result.sigma_reason[k], HasSubstr("direction"));
  }
  ASSERT_TRUE(result.sigma[kPitchOffset].has_value());
  EXPECT_NEAR(result.calibration.pitch_offset_deg, Truth().pitch_offset_deg,
              5 * *result.sigma[kPitchOffset]);
}

TEST(Refine, FarTargetsWithAnglesOnlyLeaveTheTranslationUndetermined) {
  SimulationOptions sim;
  sim.num_targets = 40;
  sim.min_range = 2e6;
  sim.max_range = 5e6;
  sim.gimbal_ranges = false;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  RefineOptions options;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  for (int k = kTx; k <= kTz; ++k) {
    EXPECT_FALSE(result.sigma[k].has_value()) << ParameterName(k);
    EXPECT_THAT(result.sigma_reason[k], HasSubstr("too far"));
  }
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_THAT(summary.FullReport(), HasSubstr("not determined in practice"));
  // The rotation and the pitch offset are still determined.
  for (int k : {kRoll, kPitch, kYaw, kPitchOffset}) EXPECT_TRUE(result.sigma[k].has_value());
  // With laser ranges the same geometry determines the translation along the lines of sight.
  sim.gimbal_ranges = true;
  sim.min_range = 200.0;
  sim.max_range = 3000.0;
  Refine(options, Simulate(sim, Truth()).observations, &result, &summary);
  for (int k = kTx; k <= kTz; ++k) EXPECT_TRUE(result.sigma[k].has_value()) << ParameterName(k);
}

TEST(Refine, FixedParametersAreHeld) {
  SimulationOptions sim;
  sim.num_targets = 30;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  RefineOptions options;
  std::string error;
  ASSERT_TRUE(options.fixed.Parse("translation,pitch_offset", &error));
  Calibration start = Truth();
  start.translation_in_gimbal = Eigen::Vector3d(1.0, 2.0, 3.0);
  start.pitch_offset_deg = 0.5;
  options.initial_guess = InitialGuess::kGiven;
  options.initial_calibration = start;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  EXPECT_EQ(result.calibration.translation_in_gimbal, Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_NEAR(result.calibration.pitch_offset_deg, 0.5, 1e-12);
  EXPECT_EQ(summary.num_free_parameters, 3);
  EXPECT_THAT(result.sigma_reason[kTx], HasSubstr("fixed"));
  EXPECT_FALSE(options.fixed.Parse("rotation,bogus", &error));
  EXPECT_THAT(error, HasSubstr("bogus"));
}

TEST(Refine, NoFalseResidualsAcrossTheAzimuthWrapOrNearTheZenith) {
  Calibration truth = Truth();
  ObservationSet set;
  set.convention = truth.convention;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 24; ++i) {
    // Targets straddling North (az 359.99 / 0.01) and some within 0.01 deg of the zenith.
    const double az = (i % 2 == 0) ? 359.995 + 0.004 * u(rng) : 0.005 + 0.004 * u(rng);
    const double el = (i % 3 == 0) ? 89.99 + 0.009 * u(rng) : 10.0 + 30.0 * (i / 24.0);
    const double range = 500.0 + 40.0 * i;
    const Eigen::Vector3d x = range * UnitVectorFromAzEl(az + 15.0 * (i % 5), el, truth.convention);
    const GimbalReading r = GimbalCommandForTarget(truth, x);
    Observation o;
    o.gimbal_az_deg = r.az_deg;
    o.gimbal_el_deg = std::min(r.el_deg, 90.0);
    o.gimbal_range = r.range;
    o.target_in_local = x;
    set.observations.push_back(o);
  }
  RefineOptions options;
  RefineResult result;
  RefineSummary summary;
  Refine(options, set, &result, &summary);
  EXPECT_TRUE(std::isfinite(summary.final_cost));
  EXPECT_LT(summary.final_cost, 1e-12) << summary.FullReport();
  EXPECT_EQ(summary.num_outliers, 0);
  const auto e = Errors(result.calibration, truth);
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(e[k], 0.0, 1e-8) << ParameterName(k);
}

// Normalised squared error of the 7 parameters: e^T C^-1 e ~ chi-square(7) when the covariance is
// honest.
TEST(Refine, MonteCarloErrorsMatchThePredictedCovariance) {
  const int kTrials = 60;
  double sum_nse = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    SimulationOptions sim;
    sim.num_targets = 40;
    sim.min_range = 100.0;
    sim.max_range = 1500.0;
    sim.angle_noise_arcsec = 5.0;
    sim.range_noise = 0.3;
    sim.seed = 1000 + trial;
    const SimulatedSurvey survey = Simulate(sim, Truth());
    RefineOptions options;
    options.sigma_arcsec = 5.0;
    options.sigma_range = 0.3;
    RefineResult result;
    RefineSummary summary;
    Refine(options, survey.observations, &result, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
    const Eigen::Matrix<double, 7, 1> e = Errors(result.calibration, survey.truth);
    sum_nse += e.dot(result.covariance.ldlt().solve(e));
  }
  const double mean_nse = sum_nse / kTrials;
  // chi2(7 x 60) / 60 has mean 7 and standard deviation sqrt(14 / 60) = 0.48; the a posteriori
  // variance factor adds a little spread.
  EXPECT_GT(mean_nse, 7.0 - 3 * 0.48 - 0.5);
  EXPECT_LT(mean_nse, 7.0 + 3 * 0.48 + 0.5);
}

TEST(Refine, RobustLossesRecoverTheTruthWithTwentyPercentOutliers) {
  SimulationOptions sim;
  sim.num_targets = 200;
  sim.angle_noise_arcsec = 5.0;
  sim.range_noise = 0.3;
  sim.outlier_fraction = 0.2;
  sim.outlier_size_deg = 1.0;
  sim.seed = 77;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  for (LossType loss : {LossType::kHuber, LossType::kCauchy, LossType::kSoftL1, LossType::kArctan,
                        LossType::kTukey}) {
    RefineOptions options;
    options.loss = loss;
    options.sigma_range = 0.3;
    RefineResult result;
    RefineSummary summary;
    Refine(options, survey.observations, &result, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << LossTypeName(loss) << "\n" << summary.FullReport();
    const auto e = Errors(result.calibration, survey.truth);
    for (int k = 0; k < 7; ++k) {
      ASSERT_TRUE(result.sigma[k].has_value());
      EXPECT_LT(std::abs(e[k]), 4.0 * *result.sigma[k])
          << LossTypeName(loss) << " " << ParameterName(k);
    }
    // The classification finds the simulated outliers.
    int found = 0, true_outliers = 0;
    for (size_t i = 0; i < survey.is_outlier.size(); ++i) {
      true_outliers += survey.is_outlier[i];
      found += survey.is_outlier[i] && result.residuals[i].outlier;
    }
    EXPECT_GE(found, true_outliers * 9 / 10) << LossTypeName(loss);
    EXPECT_LE(summary.num_outliers, true_outliers + 3) << LossTypeName(loss);
  }
  // The paper's flow, a least-squares method, is pulled far off by the same outliers.
  PaperFlowOptions po;
  po.max_iterations = 2000;
  Calibration paper;
  EstimatePaperFlow(po, survey.observations, &paper, nullptr);
  const auto e = Errors(paper, survey.truth);
  EXPECT_GT(e.head<3>().cwiseAbs().maxCoeff(), 0.01);
}

TEST(Refine, ThirtyPercentOutliersFromTheClosedFormGuess) {
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.outlier_fraction = 0.3;
  sim.outlier_size_deg = 3.0;
  sim.seed = 5;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  RefineOptions options;
  options.loss = LossType::kCauchy;
  options.sigma_range = 0.3;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  const auto e = Errors(result.calibration, survey.truth);
  for (int k = 0; k < 7; ++k) EXPECT_LT(std::abs(e[k]), 4.0 * *result.sigma[k]) << ParameterName(k);
}

TEST(Refine, InvalidOptionsAreRejected) {
  RefineOptions options;
  options.sigma_arcsec = 0.0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  RefineResult result;
  EXPECT_THROW(Refine(options, PaperExample(), &result, nullptr), Error);
  LossType loss;
  EXPECT_TRUE(ParseLossType("soft_l1", &loss));
  EXPECT_EQ(loss, LossType::kSoftL1);
  EXPECT_FALSE(ParseLossType("l1", &loss));
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// A ground survey with laser ranges recovers the 7 parameters and the axis terms together at the
// noise level.
TEST(Refine, GroundSurveyRecoversSevenParametersAndAxisTermsTogether) {
  Calibration truth =
      Calibration::FromParameters({0.05, -0.08, 33.0}, Eigen::Vector3d(0.3, -0.2, 0.15), 0.02,
                                  AzimuthConvention::kNorthClockwise);
  truth.terms.arcsec = {25.0, -15.0, 12.0, 4.0};  // CA, NPAE, TF, TX
  SimulationOptions sim;
  sim.num_targets = 400;
  sim.min_el_deg = 5.0;
  sim.max_el_deg = 80.0;
  sim.min_range = 200.0;
  sim.max_range = 4000.0;
  sim.angle_noise_arcsec = 2.0;
  sim.range_noise = 0.05;
  sim.seed = 31;
  const SimulatedSurvey survey = Simulate(sim, truth);
  RefineOptions options;
  options.sigma_arcsec = 2.0;
  options.sigma_range = 0.05;
  for (int k : {kTermCA, kTermNPAE, kTermTF, kTermTX}) options.terms[k] = true;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  const auto e = Errors(result.calibration, truth);
  for (int k = 0; k < 7; ++k) {
    ASSERT_TRUE(result.sigma[k].has_value()) << ParameterName(k);
    EXPECT_LT(std::abs(e[k]), 4.0 * *result.sigma[k]) << ParameterName(k);
  }
  for (int k = 0; k < kNumAxisTerms; ++k) {
    ASSERT_TRUE(TermSigma(result, k).has_value()) << AxisTermName(k);
    EXPECT_LT(std::abs(result.calibration.terms.arcsec[k] - truth.terms.arcsec[k]),
              4.0 * *TermSigma(result, k))
        << AxisTermName(k);
    EXPECT_LT(*TermSigma(result, k), 2.0) << AxisTermName(k);
  }
  // Guidance with the fitted terms inverts localisation.
  const GimbalReading reading{123.0, 37.0, 1500.0};
  const GimbalReading back =
      GimbalCommandForTarget(result.calibration, TargetInLocal(result.calibration, reading));
  EXPECT_NEAR(back.az_deg, reading.az_deg, 1e-9);
  EXPECT_NEAR(back.el_deg, reading.el_deg, 1e-9);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

TEST(Refine, LaserRangeConstantAndScaleAreRecovered) {
  Calibration truth =
      Calibration::FromParameters({0.05, -0.08, 33.0}, Eigen::Vector3d(0.3, -0.2, 0.15), 0.02,
                                  AzimuthConvention::kNorthClockwise);
  truth.range_terms.constant_m = 0.8;
  truth.range_terms.scale_ppm = 40.0;
  SimulationOptions sim;
  sim.num_targets = 400;
  sim.range_noise = 0.05;
  sim.seed = 12;
  const SimulatedSurvey survey = Simulate(sim, truth);
  RefineOptions options;
  options.sigma_range = 0.05;
  options.terms[kTermRC] = options.terms[kTermRS] = true;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  ASSERT_TRUE(TermSigma(result, kTermRC) && TermSigma(result, kTermRS));
  EXPECT_NEAR(result.calibration.range_terms.constant_m, 0.8, 4 * *TermSigma(result, kTermRC));
  EXPECT_NEAR(result.calibration.range_terms.scale_ppm, 40.0, 4 * *TermSigma(result, kTermRS));
  EXPECT_LT(*TermSigma(result, kTermRC), 0.05);
  const auto e = Errors(result.calibration, truth);
  for (int k = 0; k < 7; ++k) EXPECT_LT(std::abs(e[k]), 4.0 * *result.sigma[k]) << ParameterName(k);
  // Without laser ranges the range terms are refused.
  sim.gimbal_ranges = false;
  EXPECT_THROW(Refine(options, Simulate(sim, truth).observations, &result, &summary), Error);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// Regression: without per-observation residuals the sky RMS used cos E = 1 (a call read its
// argument before the callee had set it).
TEST(Refine, StatisticsAreTheSameWithoutResiduals) {
  SimulationOptions sim;
  sim.num_targets = 100;
  sim.min_el_deg = 30.0;
  sim.max_el_deg = 70.0;  // far from the horizon: cos E matters
  const ObservationSet set =
      Simulate(sim, Calibration::FromParameters({0.1, -0.2, 12.0}, {0.15, -0.1, 0.25}, -0.05,
                                                AzimuthConvention::kNorthClockwise))
          .observations;
  RefineOptions options;
  RefineResult with, without;
  RefineSummary s1, s2;
  Refine(options, set, &with, &s1);
  options.compute_residuals = false;
  Refine(options, set, &without, &s2);
  EXPECT_DOUBLE_EQ(with.statistics.sky_rms_arcsec, without.statistics.sky_rms_arcsec);
  EXPECT_DOUBLE_EQ(with.statistics.rms_az_deg, without.statistics.rms_az_deg);
  EXPECT_LT(with.statistics.sky_rms_arcsec,
            3600 * std::hypot(with.statistics.rms_az_deg, with.statistics.rms_el_deg));
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// The default classification threshold is the w-test's family-wise critical value: a survey of
// 1e5 observations without blunders flags none (or one, with probability about w_test_alpha),
// where a fixed 4-sigma rule flags a score.
TEST(Refine, CleanLargeSurveyFlagsAtMostOneOutlier) {
  SimulationOptions sim;
  sim.num_targets = 100000;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  RefineOptions options;
  options.sigma_range = 0.3;
  options.compute_residuals = false;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  EXPECT_LE(summary.num_outliers, 1);
  EXPECT_GT(summary.outlier_threshold, 5.0);  // ~5.5 over 3e5 components at alpha 0.001
  options.outlier_threshold = 4.0;
  Refine(options, survey.observations, &result, &summary);
  EXPECT_GT(summary.num_outliers, 5);
}

// Under --loss=none with data snooping the outliers are the observations snooping rejected: one
// count (summary, flags), and no "pulled by blunders" warning once the global test accepts.
TEST(Refine, DataSnoopingsRejectionsAreTheOutliers) {
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.outlier_fraction = 0.15;
  const SimulatedSurvey survey = Simulate(sim, Truth());
  RefineOptions options;
  options.loss = LossType::kNone;
  options.sigma_range = 0.3;
  options.data_snooping = true;
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  ASSERT_TRUE(summary.global_test.accepted);
  EXPECT_EQ(summary.num_outliers, summary.num_rejected);
  EXPECT_EQ(summary.num_outliers_kept, 0);
  EXPECT_FALSE(summary.residuals_look_non_normal);
  EXPECT_TRUE(summary.IsSolutionUsable());
  int flagged = 0, planted = 0;
  for (size_t i = 0; i < result.residuals.size(); ++i) {
    flagged += result.residuals[i].outlier;
    planted += survey.is_outlier[i];
    EXPECT_EQ(result.residuals[i].outlier, result.residuals[i].rejected) << i;
  }
  EXPECT_EQ(flagged, summary.num_outliers);
  EXPECT_EQ(summary.num_rejected, planted);
  for (const std::string& w : summary.warnings) EXPECT_THAT(w, Not(HasSubstr("not usable")));
  // Without snooping the same fit keeps them: they are flagged by the w-test and the fit is not
  // usable.
  options.data_snooping = false;
  Refine(options, survey.observations, &result, &summary);
  EXPECT_EQ(summary.num_outliers, summary.num_outliers_kept);
  EXPECT_GT(summary.num_outliers, planted);
  EXPECT_TRUE(summary.residuals_look_non_normal);
  EXPECT_FALSE(summary.IsSolutionUsable());
}

}  // namespace
}  // namespace eocal
