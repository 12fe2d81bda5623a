#include "eocal/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace eocal
