// Property tests: what must not change the answer. Scaling every weight by one factor, changing
// the length unit of the survey (with the length-unit options), reordering the observations, and
// writing the same survey in the other azimuth convention.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>

#include "eocal/refine.h"
#include "eocal/simulate.h"

namespace eocal {
namespace {

Calibration Truth() {
  return Calibration::FromParameters({0.2, -0.15, 33.0}, Eigen::Vector3d(0.4, -0.3, 0.25), 0.03,
                                     AzimuthConvention::kNorthClockwise);
}

ObservationSet Survey() {
  SimulationOptions sim;
  sim.num_targets = 150;
  sim.outlier_fraction = 0.1;
  sim.seed = 77;
  ObservationSet set = Simulate(sim, Truth()).observations;
  // Unequal weights, so that their normalisation matters.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> w(0.5, 2.0);
  for (Observation& o : set.observations) o.weight = w(rng);
  return set;
}

RefineOptions Options() {
  RefineOptions options;
  options.loss = LossType::kCauchy;
  options.sigma_range = 0.3;
  return options;
}

void RefineOk(const RefineOptions& options, const ObservationSet& set, RefineResult* result,
              RefineSummary* summary) {
  Refine(options, set, result, summary);
  ASSERT_TRUE(summary->converged) << summary->FullReport();
}

double RotationDifferenceArcsec(const Calibration& a, const Calibration& b) {
  return RadToDeg(
             Eigen::AngleAxisd(a.local_from_gimbal.transpose() * b.local_from_gimbal).angle()) *
         3600.0;
}

void ExpectSame(const RefineResult& a, const RefineResult& b, double translation_scale,
                const char* what) {
  EXPECT_LT(RotationDifferenceArcsec(a.calibration, b.calibration), 1e-6) << what;
  EXPECT_NEAR(a.calibration.pitch_offset_deg, b.calibration.pitch_offset_deg, 1e-10) << what;
  EXPECT_LT((a.calibration.translation_in_gimbal * translation_scale -
             b.calibration.translation_in_gimbal)
                .norm(),
            1e-7 * translation_scale)
      << what;
  for (int k = 0; k < kNumParameters; ++k) {
    ASSERT_EQ(a.sigma[k].has_value(), b.sigma[k].has_value()) << what << " " << ParameterName(k);
    if (!a.sigma[k]) continue;
    const double scale = (k >= kTx && k <= kTz) ? translation_scale : 1.0;
    EXPECT_NEAR(*a.sigma[k] * scale, *b.sigma[k], 1e-6 * *b.sigma[k]) << what << ParameterName(k);
  }
}

TEST(Invariance, ScalingEveryWeightChangesNothing) {
  const ObservationSet set = Survey();
  RefineResult base, scaled;
  RefineSummary bs, ss;
  RefineOk(Options(), set, &base, &bs);
  for (double factor : {1e-20, 1e-40, 1e-300, 1e300, 1e20}) {
    ObservationSet s = set;
    for (Observation& o : s.observations) o.weight *= factor;
    RefineOk(Options(), s, &scaled, &ss);
    ExpectSame(base, scaled, 1.0, "weights");
    EXPECT_EQ(bs.num_outliers, ss.num_outliers) << factor;
    EXPECT_NEAR(bs.variance_factor, ss.variance_factor, 1e-8 * bs.variance_factor) << factor;
  }
}

TEST(Invariance, MillimetresInsteadOfMetresScaleOnlyTheTranslation) {
  const ObservationSet set = Survey();
  ObservationSet mm = set;
  for (Observation& o : mm.observations) {
    o.target_in_local *= 1000.0;
    if (o.has_gimbal_range()) o.gimbal_range *= 1000.0;
  }
  RefineOptions options = Options(), options_mm = Options();
  options_mm.sigma_range *= 1000.0;  // the range sigma in the survey's unit: nothing else
  RefineResult m, millimetre;
  RefineSummary ms, mms;
  RefineOk(options, set, &m, &ms);
  RefineOk(options_mm, mm, &millimetre, &mms);
  ExpectSame(m, millimetre, 1000.0, "units");
  EXPECT_EQ(ms.num_outliers, mms.num_outliers);
}

// A property over units: metres, millimetres and kilometres, each with the range sigma in its
// unit and nothing else changed, give the same verdicts (which sigmas exist, and why not) and the
// same sigmas but for the unit. The translation's determinability bound is relative (issue 26, 7).
TEST(Invariance, TheUnitOfLengthChangesNothingButTheUnit) {
  const ObservationSet set = Survey();
  RefineResult m;
  RefineSummary ms;
  RefineOk(Options(), set, &m, &ms);
  for (double unit : {1000.0, 1e-3}) {  // millimetres, kilometres
    ObservationSet scaled = set;
    for (Observation& o : scaled.observations) {
      o.target_in_local *= unit;
      if (o.has_gimbal_range()) o.gimbal_range *= unit;
    }
    RefineOptions options = Options();
    options.sigma_range *= unit;
    RefineResult r;
    RefineSummary rs;
    RefineOk(options, scaled, &r, &rs);
    // The same estimate to the solver's tolerance (the kilometre survey's numbers are 1e6 times
    // smaller than the millimetre one's: its last digits differ), the same sigmas but the unit.
    EXPECT_LT(RotationDifferenceArcsec(m.calibration, r.calibration), 1e-4) << unit;
    EXPECT_NEAR(m.calibration.pitch_offset_deg, r.calibration.pitch_offset_deg, 1e-8) << unit;
    EXPECT_LT(
        (m.calibration.translation_in_gimbal * unit - r.calibration.translation_in_gimbal).norm(),
        1e-6 * unit)
        << unit;
    for (int k = 0; k < kNumParameters; ++k) {
      ASSERT_EQ(m.sigma[k].has_value(), r.sigma[k].has_value()) << unit << ParameterName(k);
      EXPECT_EQ(m.sigma_reason[k].empty(), r.sigma_reason[k].empty()) << unit << ParameterName(k);
      if (!m.sigma[k]) continue;
      const double scale = (k >= kTx && k <= kTz) ? unit : 1.0;
      EXPECT_NEAR(*m.sigma[k] * scale, *r.sigma[k], 1e-5 * *r.sigma[k]) << unit << ParameterName(k);
    }
    EXPECT_EQ(ms.weakly_determined.size(), rs.weakly_determined.size()) << unit;
  }
}

TEST(Invariance, TheOrderOfTheObservationsDoesNotMatter) {
  const ObservationSet set = Survey();
  ObservationSet shuffled = set;
  std::mt19937 rng(11);
  std::shuffle(shuffled.observations.begin(), shuffled.observations.end(), rng);
  RefineResult a, b;
  RefineSummary as, bs;
  RefineOk(Options(), set, &a, &as);
  RefineOk(Options(), shuffled, &b, &bs);
  ExpectSame(a, b, 1.0, "order");
  EXPECT_EQ(as.num_outliers, bs.num_outliers);
}

TEST(Invariance, BothAzimuthConventionsGiveTheSamePhysicalCalibration) {
  // x_ccw azimuth = 90 - north_cw azimuth: the same unit vectors, so the same R, T and d.
  const ObservationSet set = Survey();
  ObservationSet x = set;
  x.convention = AzimuthConvention::kXCounterClockwise;
  for (Observation& o : x.observations) o.gimbal_az_deg = WrapDeg360(90.0 - o.gimbal_az_deg);
  RefineResult a, b;
  RefineSummary as, bs;
  RefineOk(Options(), set, &a, &as);
  RefineOk(Options(), x, &b, &bs);
  EXPECT_LT(RotationDifferenceArcsec(a.calibration, b.calibration), 1e-6);
  EXPECT_NEAR(a.calibration.pitch_offset_deg, b.calibration.pitch_offset_deg, 1e-10);
  EXPECT_LT((a.calibration.translation_in_gimbal - b.calibration.translation_in_gimbal).norm(),
            1e-7);
  EXPECT_EQ(as.num_outliers, bs.num_outliers);
  EXPECT_NEAR(a.statistics.sky_rms_arcsec, b.statistics.sky_rms_arcsec, 1e-6);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// Masking (weight 0) leaves an observation out of the fit: the same estimate as deleting it,
// while its residual stays in the output, flagged masked and out of the statistics.
TEST(Invariance, MaskingAnObservationEqualsDeletingIt) {
  const ObservationSet set = Survey();
  ObservationSet masked = set, deleted = set;
  const std::vector<int> drop = {3, 17, 40};
  for (int i : drop) masked.observations[i].weight = 0.0;
  deleted.observations.clear();
  deleted.ids.clear();
  for (int i = 0; i < set.size(); ++i)
    if (std::find(drop.begin(), drop.end(), i) == drop.end())
      deleted.Add(set.observations[i], set.id(i));
  RefineResult a, b;
  RefineSummary as, bs;
  RefineOk(Options(), masked, &a, &as);
  RefineOk(Options(), deleted, &b, &bs);
  ExpectSame(a, b, 1.0, "masking");
  EXPECT_EQ(as.num_masked, 3);
  EXPECT_EQ(as.num_outliers, bs.num_outliers);
  EXPECT_NEAR(a.statistics.sky_rms_arcsec, b.statistics.sky_rms_arcsec, 1e-9);
  ASSERT_EQ(a.residuals.size(), set.observations.size());
  for (int i : drop) {
    EXPECT_TRUE(a.residuals[i].masked);
    EXPECT_FALSE(a.residuals[i].outlier);
  }
}

}  // namespace
}  // namespace eocal
