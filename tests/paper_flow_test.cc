// The paper's example (tests/data/paper_example.csv, docs/paper.md): the facts a correct
// implementation reproduces, to the precision stated in ../shared/paper/method.md.
#include "eocal/paper_flow.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eocal/csv_reader.h"
#include "eocal/residuals.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {
namespace {

constexpr double kPrinted4Decimals = 0.5e-4;

ObservationSet PaperExample(const std::string& name = "paper_example.csv") {
  CsvReadOptions read;
  read.convention = AzimuthConvention::kXCounterClockwise;
  return ReadObservationsCsv(eocal_test::DataPath(name), read);
}

Calibration PaperTruth() {
  Calibration c;
  c.local_from_gimbal = RotationX(-0.4) * RotationY(-0.5) * RotationZ(-6.0);
  c.translation_in_gimbal = Eigen::Vector3d(-0.1, -0.2, -0.3);
  c.pitch_offset_deg = -0.3;
  c.convention = AzimuthConvention::kXCounterClockwise;
  return c;
}

TEST(PaperExample, TrueEulerAnglesMatchThePaper) {
  const EulerXyzDeg e = PaperTruth().Euler();
  EXPECT_NEAR(e.roll_deg, -0.3455606, 1e-7);
  EXPECT_NEAR(e.pitch_deg, -0.5390615, 1e-7);
  EXPECT_NEAR(e.yaw_deg, -5.9966290, 1e-7);
}

TEST(PaperExample, Table2FromTrueTransformOnUncorrectedReadings) {
  const ObservationSet set = PaperExample();
  Calibration no_offset = PaperTruth();
  no_offset.pitch_offset_deg = 0.0;
  const double expected[3][2] = {{135.0385, 15.6445}, {269.9892, -5.4630}, {45.9936, 32.4037}};
  for (int i = 0; i < 3; ++i) {
    const Observation& o = set.observations[i];
    const Eigen::Vector3d b =
        TargetInLocal(no_offset, {o.gimbal_az_deg, o.gimbal_el_deg, o.gimbal_range});
    const AzEl azel = AzElFromVector(b, AzimuthConvention::kXCounterClockwise);
    EXPECT_NEAR(azel.az_deg, expected[i][0], kPrinted4Decimals) << set.id(i);
    EXPECT_NEAR(azel.el_deg, expected[i][1], kPrinted4Decimals) << set.id(i);
  }
}

TEST(PaperExample, SvdOfOffsetCorrectedPointsRecoversRAndT) {
  const ObservationSet set = PaperExample();
  Calibration est;
  EstimateClosedForm(ClosedFormOptions(), set, -0.3, &est, nullptr);
  const Calibration truth = PaperTruth();
  EXPECT_LT((est.local_from_gimbal - truth.local_from_gimbal).cwiseAbs().maxCoeff(), 1e-11);
  EXPECT_LT((est.translation_in_gimbal - truth.translation_in_gimbal).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(PaperExample, InverseWithTrueParametersReproducesReadings) {
  const ObservationSet set = PaperExample();
  const Calibration truth = PaperTruth();
  for (int i = 0; i < set.size(); ++i) {
    const Observation& o = set.observations[i];
    const GimbalReading cmd = GimbalCommandForTarget(truth, o.target_in_local);
    // The readings are printed to 12 decimals in the CSV.
    EXPECT_NEAR(WrapDeg180(cmd.az_deg - o.gimbal_az_deg), 0.0, 1e-11) << set.id(i);
    EXPECT_NEAR(cmd.el_deg - o.gimbal_el_deg, 0.0, 1e-11) << set.id(i);
    EXPECT_NEAR(cmd.range - o.gimbal_range, 0.0, 1e-11) << set.id(i);
  }
}

TEST(PaperExample, PrintedRotationMatrixMatches) {
  // The paper's R to 4 decimals, with its first element read as 0.9945 (OCR'd as 0.0095).
  const double printed[3][3] = {
      {0.9945, 0.1045, -0.0087}, {-0.1045, 0.9945, 0.0070}, {0.0094, -0.0060, 0.9999}};
  const Eigen::Matrix3d r = PaperTruth().local_from_gimbal;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(r(a, b), printed[a][b], 0.6e-4) << a << "," << b;
}

TEST(PaperExample, FlowConvergesToTheTrueSevenParameters) {
  const ObservationSet set = PaperExample();
  PaperFlowOptions options;
  options.tolerance_deg = 1e-10;
  Calibration est;
  PaperFlowSummary summary;
  EstimatePaperFlow(options, set, &est, &summary);
  ASSERT_TRUE(summary.converged) << summary.message;
  const Calibration truth = PaperTruth();
  EXPECT_NEAR(est.pitch_offset_deg, -0.3, 1e-8);
  EXPECT_LT((est.local_from_gimbal - truth.local_from_gimbal).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((est.translation_in_gimbal - truth.translation_in_gimbal).cwiseAbs().maxCoeff(), 1e-8);
  // Every pass refits R and T: the RMS decreases monotonically (slow geometric convergence).
  ASSERT_GT(summary.num_passes(), 10);
  for (int i = 1; i < summary.num_passes(); ++i)
    EXPECT_LE(summary.passes[i].rms_el_deg, summary.passes[i - 1].rms_el_deg * (1 + 1e-9));
  // The offset is the running sum of the increments.
  double sum = 0.0;
  for (const PaperFlowPass& p : summary.passes) sum += p.mean_pitch_diff_deg;
  EXPECT_NEAR(sum, est.pitch_offset_deg, 1e-12);
  EXPECT_DOUBLE_EQ(summary.passes.back().offset_deg, est.pitch_offset_deg);
}

TEST(PaperExample, PaperStopRuleIsMetWithinItsTolerance) {
  const ObservationSet set = PaperExample();
  Calibration est;
  PaperFlowSummary summary;
  EstimatePaperFlow(PaperFlowOptions(), set, &est, &summary);
  ASSERT_TRUE(summary.converged);
  EXPECT_LT(summary.passes.back().rms_az_deg, 1e-7);
  EXPECT_LT(summary.passes.back().rms_el_deg, 1e-7);
  EXPECT_NEAR(est.pitch_offset_deg, -0.3, 1e-5);
}

TEST(PaperExample, Table1NeverReachesTheStopRuleAndSaysSo) {
  const ObservationSet set = PaperExample("paper_table1.csv");
  PaperFlowOptions options;
  options.max_iterations = 500;
  Calibration est;
  PaperFlowSummary summary;
  EstimatePaperFlow(options, set, &est, &summary);
  EXPECT_FALSE(summary.converged);
  EXPECT_EQ(summary.num_passes(), 500);
  EXPECT_NE(summary.message.find("NOT converged"), std::string::npos);
  EXPECT_NE(summary.BriefReport().find("NOT converged"), std::string::npos);
  // The residual floor of the 2-decimal readings (method.md: ~0.003 deg az, ~0.001 deg el).
  EXPECT_GT(summary.passes.back().rms_az_deg, 1e-3);
  EXPECT_LT(summary.passes.back().rms_az_deg, 1e-2);
}

TEST(PaperFlow, RejectsInvalidOptions) {
  PaperFlowOptions options;
  options.max_iterations = 0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  Calibration est;
  EXPECT_THROW(EstimatePaperFlow(options, PaperExample(), &est, nullptr), Error);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// On a survey whose ranges vary widely the paper's flow diverges (docs/refinement.md): it must
// stop and say so within a few dozen passes, not run to its cap.
TEST(PaperFlow, StopsAndSaysSoWhenItDiverges) {
  const Calibration truth =
      Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25), -0.05,
                                  AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 2000;
  const SimulatedSurvey survey = Simulate(sim, truth);
  PaperFlowOptions options;
  int calls = 0;
  options.progress = [&](int pass) { calls = pass; };
  Calibration c;
  PaperFlowSummary summary;
  EstimatePaperFlow(options, survey.observations, &c, &summary);
  EXPECT_FALSE(summary.converged);
  EXPECT_TRUE(summary.diverged);
  EXPECT_LT(summary.num_passes(), 200);
  EXPECT_EQ(calls, summary.num_passes());
  EXPECT_NE(summary.message.find("diverged after"), std::string::npos) << summary.message;
  EXPECT_NE(summary.BriefReport().find("diverged"), std::string::npos);
  // The RMS did grow over the last divergence_passes passes.
  const auto& p = summary.passes;
  ASSERT_GE(p.size(), 21u);
  EXPECT_GT(std::hypot(p.back().rms_az_deg, p.back().rms_el_deg),
            std::hypot(p[p.size() - 21].rms_az_deg, p[p.size() - 21].rms_el_deg));
}

}  // namespace
}  // namespace eocal
