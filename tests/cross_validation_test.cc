// Cross-validation: the prediction errors agree with the covariance on a well-modelled survey,
// exceed the fit's own residuals when the model overfits few targets, and hold out repeated
// targets together.
#include "eocal/cross_validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "eocal/error.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {
namespace {

Calibration Truth() {
  return Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25), -0.05,
                                     AzimuthConvention::kNorthClockwise);
}

RefineOptions Options() {
  RefineOptions o;
  o.sigma_arcsec = 5.0;
  o.sigma_range = 0.3;
  return o;
}

// A simulated survey of num_targets targets, with the id of observation i "T" + id_of(i).
template <typename IdOf>
ObservationSet SurveyWithIds(int num_targets, std::uint64_t seed, IdOf id_of) {
  SimulationOptions sim;
  sim.num_targets = num_targets;
  sim.seed = seed;
  ObservationSet set = Simulate(sim, Truth()).observations;
  set.ids.clear();
  for (int i = 0; i < set.size(); ++i) set.ids.push_back("T" + std::to_string(id_of(i)));
  return set;
}

CrossValidationResult CrossValidateFit(const RefineOptions& options, const ObservationSet& set,
                                       int folds) {
  RefineResult r;
  RefineSummary s;
  Refine(options, set, &r, &s);
  CrossValidationOptions cv;
  cv.folds = folds;
  return CrossValidate(options, set, r, s, cv);
}

TEST(CrossValidation, AgreesWithTheCovarianceOnAWellModelledSurvey) {
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.min_el_deg = -1.0;
  sim.max_el_deg = 3.0;  // near the horizon (statistics_test.cc explains why)
  sim.seed = 21;
  const CrossValidationResult cv =
      CrossValidateFit(Options(), Simulate(sim, Truth()).observations, 10);
  EXPECT_EQ(cv.num_predicted, 300);
  EXPECT_EQ(cv.failed_folds, 0);
  EXPECT_NEAR(cv.azimuth.rms_arcsec / cv.predicted_azimuth_arcsec, 1.0, 0.1);
  EXPECT_NEAR(cv.elevation.rms_arcsec / cv.predicted_elevation_arcsec, 1.0, 0.1);
  // A held-out residual is larger than a fitted one by about sqrt(1 + u/n) (u = 7 parameters).
  EXPECT_GT(cv.total.rms_arcsec, cv.fit_total.rms_arcsec);
  EXPECT_LT(cv.total.rms_arcsec, 1.05 * cv.fit_total.rms_arcsec);
  EXPECT_GT(cv.total.p95_arcsec, cv.total.rms_arcsec);
}

TEST(CrossValidation, ShowsOverfittingThatTheFitResidualsHide) {
  // 12 targets, 11 parameters (the 7 and CA, NPAE, TF, TX): the fit's residuals are small, the
  // predictions are not.
  SimulationOptions sim;
  sim.num_targets = 12;
  sim.min_el_deg = 5.0;
  sim.max_el_deg = 60.0;
  sim.seed = 4;
  RefineOptions o = Options();
  o.loss = LossType::kNone;
  std::string error;
  ASSERT_TRUE(ParseTermList("CA,NPAE,TF,TX", &o.terms, &error));
  const CrossValidationResult cv =
      CrossValidateFit(o, Simulate(sim, Truth()).observations, 12);  // LOO
  EXPECT_GT(cv.total.rms_arcsec, 1.3 * cv.fit_total.rms_arcsec);
}

TEST(CrossValidation, RepeatedIdsAreHeldOutTogetherAndFoldsAreChecked) {
  const ObservationSet set = SurveyWithIds(60, 5, [](int i) { return i / 3; });
  RefineOptions o = Options();
  const CrossValidationResult cv =
      CrossValidateFit(o, set, 20);  // 20 targets of 3 observations: LOO
  EXPECT_EQ(cv.num_groups, 20);
  EXPECT_THROW(CrossValidateFit(o, set, 21), Error);
  EXPECT_THROW(CrossValidateFit(o, set, 1), Error);
}

TEST(CrossValidation, MaskedObservationsAreLeftOutAsIfAbsent) {
  // Every fifth observation masked: the folds (dealt over the unmasked targets), their training
  // sets and the scores are those of the survey without them.
  SimulationOptions sim;
  sim.num_targets = 150;
  sim.seed = 8;
  const ObservationSet all = Simulate(sim, Truth()).observations;
  ObservationSet masked = all, without = all;
  without.observations.clear();
  without.ids.clear();
  for (int i = 0; i < all.size(); ++i) {
    if (i % 5 == 0) {
      masked.observations[i].weight = 0.0;
    } else {
      without.Add(all.observations[i], all.id(i));
    }
  }
  const CrossValidationResult a = CrossValidateFit(Options(), masked, 6);
  const CrossValidationResult b = CrossValidateFit(Options(), without, 6);
  EXPECT_EQ(a.num_groups, 120);
  EXPECT_EQ(a.num_predicted, b.num_predicted);
  EXPECT_NEAR(a.total.rms_arcsec, b.total.rms_arcsec, 1e-6 * b.total.rms_arcsec);
  EXPECT_NEAR(a.azimuth.p95_arcsec, b.azimuth.p95_arcsec, 1e-6 * b.azimuth.p95_arcsec);
  EXPECT_NEAR(a.fit_total.rms_arcsec, b.fit_total.rms_arcsec, 1e-6 * b.fit_total.rms_arcsec);
}

TEST(CrossValidation, AnglesOnlyPredictsWithoutTheRanges) {
  // use_ranges = false on a survey with laser ranges: the survey without them, prediction too.
  SimulationOptions sim;
  sim.num_targets = 120;
  sim.seed = 10;
  const ObservationSet with = Simulate(sim, Truth()).observations;
  ObservationSet without = with;
  without.DropGimbalRanges();
  ASSERT_FALSE(without.AnyHasGimbalRange());
  RefineOptions o = Options();
  o.use_ranges = false;
  const CrossValidationResult a = CrossValidateFit(o, with, 6);
  const CrossValidationResult b = CrossValidateFit(o, without, 6);
  EXPECT_EQ(a.num_predicted, b.num_predicted);
  EXPECT_DOUBLE_EQ(a.total.rms_arcsec, b.total.rms_arcsec);
  EXPECT_DOUBLE_EQ(a.elevation.p95_arcsec, b.elevation.p95_arcsec);
  EXPECT_DOUBLE_EQ(a.fit_total.rms_arcsec, b.fit_total.rms_arcsec);
}

TEST(CrossValidation, TheTwoPhasesAreTheWhole) {
  // PredictHeldOut() before the full fit (as Calibrate() runs them), then ScoreCrossValidation().
  const ObservationSet set = SurveyWithIds(90, 9, [](int i) { return i % 45; });
  CrossValidationOptions cv;
  cv.folds = 5;
  const HeldOutPredictions held = PredictHeldOut(Options(), set, cv);
  EXPECT_EQ(held.num_groups, 45);
  ASSERT_EQ(held.sky_errors.size(), 90u);
  EXPECT_EQ(held.failed_folds, 0);
  for (const HeldOutPredictions::SkyError& e : held.sky_errors)  // every one predicted
    EXPECT_FALSE(std::isnan(e.azimuth_arcsec) || std::isnan(e.elevation_arcsec));
  RefineResult r;
  RefineSummary s;
  RefineOptions o = Options();
  o.compute_residuals = true;
  Refine(o, set, &r, &s);
  const CrossValidationResult scored = ScoreCrossValidation(held, o, set, r, s);
  const CrossValidationResult whole = CrossValidate(o, set, r, s, cv);
  EXPECT_EQ(scored.num_predicted, whole.num_predicted);
  EXPECT_DOUBLE_EQ(scored.total.rms_arcsec, whole.total.rms_arcsec);
  EXPECT_DOUBLE_EQ(scored.predicted_azimuth_arcsec, whole.predicted_azimuth_arcsec);
}

TEST(CrossValidation, ThroughTheCli) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(eocal_test::RunEocal("simulate --num_targets=80 --output=" + dir + "/s.csv").exit_code,
            0);
  const auto r = eocal_test::RunEocal(
      "calibrate --observations=" + dir +
      "/s.csv --cross_validate=8 --residuals=false --output=" + dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("cross-validation (8 folds over 80 targets"), std::string::npos);
  std::ifstream in(dir + "/c.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["cross_validation"]["folds"], 8);
  EXPECT_GT(j["cross_validation"]["total"]["rms_arcsec"].get<double>(), 0.0);
  EXPECT_FALSE(j.contains("residuals") && !j["residuals"].empty());
  // Not a flag of the closed form: a usage error.
  EXPECT_EQ(eocal_test::RunEocal("calibrate --observations=" + dir +
                                 "/s.csv --method=svd --cross_validate=8")
                .exit_code,
            2);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// Each fold repeats the full fit's outlier handling: under --loss=none with data snooping a
// survey with 15% blunders predicts held-out directions as well as the robust fit does (the
// folds used to fit without snooping, blunders and all).
TEST(CrossValidation, FoldsRepeatTheFitsDataSnooping) {
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.outlier_fraction = 0.15;
  const ObservationSet set = Simulate(sim, Truth()).observations;
  RefineOptions snooping = Options();
  snooping.loss = LossType::kNone;
  snooping.data_snooping = true;
  const CrossValidationResult a = CrossValidateFit(snooping, set, 10);
  const CrossValidationResult b = CrossValidateFit(Options(), set, 10);
  EXPECT_EQ(a.num_predicted, b.num_predicted);
  EXPECT_NEAR(a.total.rms_arcsec, b.total.rms_arcsec, 0.05 * b.total.rms_arcsec);
  EXPECT_LT(a.total.rms_arcsec, 1.2 * a.fit_total.rms_arcsec);
}

// The covariance's prediction of a held-out error uses the fold's covariance (the held-out
// point's leverage, not the in-sample one): over 1500 small surveys (20 targets, 5 folds) the
// mean predicted squared error equals the mean held-out squared error within 2% (the binomial
// of 30000 squared errors is 0.8%; the in-sample leverage was about 4% low).
TEST(CrossValidation, PredictionUsesTheHeldOutLeverage) {
  double predicted = 0.0, held_out = 0.0;
  for (int k = 0; k < 1500; ++k) {
    SimulationOptions sim;
    sim.num_targets = 20;
    sim.seed = 500 + k;
    const ObservationSet set = Simulate(sim, Truth()).observations;
    RefineOptions options = Options();
    options.loss = LossType::kNone;
    const CrossValidationResult r = CrossValidateFit(options, set, 5);
    ASSERT_EQ(r.num_predicted, 20);
    predicted +=
        std::pow(r.predicted_azimuth_arcsec, 2) + std::pow(r.predicted_elevation_arcsec, 2);
    held_out += std::pow(r.total.rms_arcsec, 2);
  }
  EXPECT_NEAR(predicted / held_out, 1.0, 0.02);
}

}  // namespace
}  // namespace eocal
