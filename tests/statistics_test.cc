#include "eocal/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "eocal/refine.h"
#include "eocal/simulate.h"

namespace eocal {
namespace {

// Against tabulated chi-square quantiles (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.4).
TEST(Statistics, ChiSquareQuantilesMatchTheTables) {
  EXPECT_NEAR(ChiSquareQuantile(0.95, 1), 3.841459, 1e-5);
  EXPECT_NEAR(ChiSquareQuantile(0.975, 10), 20.483177, 1e-5);
  EXPECT_NEAR(ChiSquareQuantile(0.025, 10), 3.246973, 1e-5);
  EXPECT_NEAR(ChiSquareQuantile(0.95, 100), 124.342113, 1e-4);
  EXPECT_NEAR(ChiSquareQuantile(0.05, 100), 77.929465, 1e-4);
  EXPECT_NEAR(ChiSquareCdf(ChiSquareQuantile(0.3, 7), 7), 0.3, 1e-10);
  const GlobalTest t = GlobalVarianceTest(1.0, 100, 0.05);
  EXPECT_TRUE(t.accepted);
  EXPECT_NEAR(t.lower, 74.221927, 1e-4);
  EXPECT_NEAR(t.upper, 129.561197, 1e-4);
  EXPECT_FALSE(GlobalVarianceTest(1.5, 100, 0.05).accepted);
}

// 1000 outlier-free surveys with the right a priori sigmas: the global test rejects in 5% +- 3% of
// them at alpha = 0.05. (The simulation adds its angle noise to the encoder azimuth, which is
// sigma cos E on the sky, while the refinement whitens the on-sky residual by sigma: near the
// horizon the two agree, so the targets are kept within 3 deg of it.)
TEST(Statistics, GlobalTestRejectsAtItsSignificance) {
  const Calibration truth =
      Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25), -0.05,
                                  AzimuthConvention::kNorthClockwise);
  RefineOptions options;
  options.loss = LossType::kNone;
  options.sigma_arcsec = 5.0;
  options.sigma_range = 0.3;
  options.compute_covariance = false;
  options.compute_residuals = false;
  int rejected = 0;
  double mean_factor = 0.0;
  const int trials = 1000;  // 200 would leave a 1.5% binomial sd on the rate; 1000, 0.7%
  for (int k = 0; k < trials; ++k) {
    SimulationOptions sim;
    sim.num_targets = 100;
    sim.min_el_deg = -1.0;
    sim.max_el_deg = 3.0;
    sim.seed = 1000 + k;
    RefineResult result;
    RefineSummary summary;
    Refine(options, Simulate(sim, truth).observations, &result, &summary);
    ASSERT_EQ(summary.global_test.redundancy, 300 - 7);
    rejected += !summary.global_test.accepted;
    mean_factor += summary.variance_factor / trials;
  }
  // The variance factor averages 1 (its sd over one survey is sqrt(2 / 293) = 0.083).
  EXPECT_NEAR(mean_factor, 1.0, 3 * 0.083 / std::sqrt(trials));
  EXPECT_NEAR(static_cast<double>(rejected) / trials, 0.05, 0.03) << rejected << " rejected";
}

TEST(Statistics, NormalQuantilesAndWTestCriticalValues) {
  // Tables: z(0.025) = 1.959964, z(0.0005) = 3.290527, z(1e-9) = 5.997807.
  EXPECT_NEAR(NormalUpperQuantile(0.025), 1.959963985, 1e-8);
  EXPECT_NEAR(NormalUpperQuantile(0.0005), 3.290526731, 1e-8);
  EXPECT_NEAR(NormalUpperQuantile(1e-9), 5.997807015, 1e-8);
  EXPECT_NEAR(NormalUpperQuantile(0.8), -0.841621234, 1e-8);
  EXPECT_NEAR(NormalUpperQuantile(1e-300), 37.04710, 1e-4);
  // Baarda's classic: alpha0 = 0.001 (one test), power 0.8: delta0 = 4.13.
  const WTestCritical one = WTestCriticalValue(0.001, 1, 0.8);
  EXPECT_NEAR(one.critical_value, 3.29, 0.005);
  EXPECT_NEAR(one.delta0, 4.13, 0.005);
  // Family-wise over 1e6 tests: alpha0 = 1e-9 (Sidak), critical value 6.11.
  const WTestCritical many = WTestCriticalValue(0.001, 1000000, 0.8);
  EXPECT_NEAR(many.alpha_single, 1.0005e-9, 1e-12);
  EXPECT_NEAR(many.critical_value, NormalUpperQuantile(0.5 * many.alpha_single), 1e-12);
  EXPECT_GT(many.critical_value, 6.0);
}

Calibration SnoopTruth() {
  return Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25), -0.05,
                                     AzimuthConvention::kNorthClockwise);
}

RefineOptions SnoopOptions(double alpha) {
  RefineOptions options;
  options.loss = LossType::kNone;
  options.sigma_arcsec = 5.0;
  options.sigma_range = 0.3;
  options.data_snooping = true;
  options.w_test_alpha = alpha;
  return options;
}

// 300 observations near the horizon (see above), with blunders of 6 sigma planted in an
// elevation, an azimuth (on the sky) and a laser range.
ObservationSet SurveyWithBlunders(uint64_t seed, std::vector<int>* planted) {
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.min_el_deg = -1.0;
  sim.max_el_deg = 3.0;
  sim.seed = seed;
  ObservationSet set = Simulate(sim, SnoopTruth()).observations;
  *planted = {40, 150, 260};
  Observation& a = set.observations[40];
  a.gimbal_el_deg += 6 * 5.0 / 3600;
  Observation& b = set.observations[150];
  b.gimbal_az_deg += 6 * 5.0 / 3600 / std::cos(b.gimbal_el_deg * M_PI / 180);
  set.observations[260].gimbal_range += 6 * 0.3;
  set.validated = false;
  return set;
}

// A 6-sigma blunder is found with probability 0.86 (WTestFalseAlarmAndDetectionRates checks the
// rate over 200 surveys): of seeds 7-12, 8, 11 and 12 find all three; seed 8 is shown here.
TEST(Statistics, DataSnoopingFindsThreePlantedBlundersAndNoOther) {
  std::vector<int> planted;
  const ObservationSet set = SurveyWithBlunders(8, &planted);
  RefineResult result;
  RefineSummary summary;
  Refine(SnoopOptions(0.001), set, &result, &summary);
  ASSERT_TRUE(summary.w_tested);
  std::vector<int> rejected = result.rejected;
  std::sort(rejected.begin(), rejected.end());
  EXPECT_EQ(rejected, planted) << summary.FullReport();
  EXPECT_EQ(summary.num_beyond_critical, 0);
  for (int i : planted) {
    EXPECT_TRUE(result.residuals[i].rejected);
    EXPECT_TRUE(result.residuals[i].outlier);
    EXPECT_GT(std::abs(result.residuals[i].w), summary.w_test.critical_value);
  }
  // The fit without them is the fit of the clean survey's other observations: near the truth.
  EXPECT_NEAR(result.calibration.Euler().roll_deg, 0.1, 3 * *result.sigma[kRoll]);
  // Without per-observation residuals (only the extremes kept) the same rejections and summary.
  RefineOptions lean = SnoopOptions(0.001);
  lean.compute_residuals = false;
  RefineResult r2;
  RefineSummary s2;
  Refine(lean, set, &r2, &s2);
  EXPECT_EQ(r2.rejected, result.rejected);
  EXPECT_EQ(s2.num_beyond_critical, summary.num_beyond_critical);
  EXPECT_DOUBLE_EQ(s2.min_redundancy, summary.min_redundancy);
  EXPECT_DOUBLE_EQ(s2.max_mdb_arcsec, summary.max_mdb_arcsec);
  // External reliability: no parameter moves by more than the largest bias-to-noise ratio times
  // its a priori sigma (the BNR bounds every function of the parameters), and each can move.
  for (int k = 0; k < kNumParameters; ++k) {
    const double a_priori_sigma = *result.sigma[k] / std::sqrt(summary.variance_factor);
    EXPECT_GT(summary.max_parameter_effect[k], 0.0) << k;
    EXPECT_LE(summary.max_parameter_effect[k], summary.max_bnr * a_priori_sigma * (1 + 1e-6)) << k;
  }
  EXPECT_EQ(s2.max_parameter_effect, summary.max_parameter_effect);
  // Every observation of the fit has its redundancy number, MDB (at least delta0 sigmas) and BNR.
  for (const ObservationResidual& o : result.residuals) {
    if (o.rejected) continue;
    ASSERT_TRUE(std::isfinite(o.redundancy));
    EXPECT_GT(o.mdb_arcsec, 5.0 * summary.w_test.delta0 * 0.99);
    EXPECT_GT(o.mdb_range, 0.3 * summary.w_test.delta0 * 0.99);
    EXPECT_GE(o.bnr, 0.0);
  }
}

TEST(Statistics, RedundancyNumbersSumToTheRedundancy) {
  SimulationOptions sim;
  sim.num_targets = 40;
  sim.seed = 3;
  const ObservationSet set = Simulate(sim, SnoopTruth()).observations;
  RefineOptions options = SnoopOptions(0.001);
  options.data_snooping = false;
  RefineResult result;
  RefineSummary summary;
  Refine(options, set, &result, &summary);
  // r_i = 1 - h_ii per component (the residuals hold the smallest of each observation): in
  // (0, 1], and at most n - u over the observations' smallest.
  double sum = 0.0;
  for (const ObservationResidual& o : result.residuals) sum += o.redundancy;
  EXPECT_LE(sum, summary.redundancy);
  EXPECT_GT(sum, 0.6 * summary.redundancy / 3);
  for (const ObservationResidual& o : result.residuals) {
    EXPECT_GT(o.redundancy, 0.0);
    EXPECT_LE(o.redundancy, 1.0);
  }
  EXPECT_EQ(summary.w_test.num_tests, 120);
  EXPECT_EQ(summary.redundancy, 120 - 7);
}

// The rates: over many blunder-free surveys the family-wise false alarm rate is alpha; planted
// 6-sigma blunders are found about as often as the noncentral normal says.
TEST(Statistics, WTestFalseAlarmAndDetectionRates) {
  const int trials = 200;
  int surveys_with_false_alarm = 0, found = 0, false_rejections = 0;
  for (int k = 0; k < trials; ++k) {
    std::vector<int> planted;
    SimulationOptions sim;
    sim.num_targets = 300;
    sim.min_el_deg = -1.0;
    sim.max_el_deg = 3.0;
    sim.seed = 5000 + k;
    RefineResult clean;
    RefineSummary clean_summary;
    RefineOptions options = SnoopOptions(0.05);
    options.compute_residuals = false;
    Refine(options, Simulate(sim, SnoopTruth()).observations, &clean, &clean_summary);
    surveys_with_false_alarm += clean_summary.num_rejected > 0;
    RefineResult result;
    RefineSummary summary;
    Refine(SnoopOptions(0.001), SurveyWithBlunders(9000 + k, &planted), &result, &summary);
    for (int i : result.rejected) {
      const bool is_planted = std::find(planted.begin(), planted.end(), i) != planted.end();
      found += is_planted;
      false_rejections += !is_planted;
    }
  }
  // Family-wise 5%: binomial sd over 200 surveys 1.5%.
  EXPECT_NEAR(static_cast<double>(surveys_with_false_alarm) / trials, 0.05, 0.03);
  // Detection of a 6-sigma blunder at the critical value 4.87 (900 tests, alpha 0.001):
  // P(|N(6 sqrt(r), 1)| > 4.87) with r about 0.99: 0.86.
  EXPECT_NEAR(static_cast<double>(found) / (3 * trials), 0.86, 0.05);
  EXPECT_LE(false_rejections, 3);  // about 0.001 per survey
}

}  // namespace
}  // namespace eocal
