// Reference targets with a survey sigma (ObservationSet::reference_sigma): the refinement
// marginalises each target. Checked against the model it claims to be: the joint problem with
// every target a parameter block and its survey prior, written here from conventions.md and
// solved by Ceres' Schur complement.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/refine.h"
#include "eocal/simulate.h"

namespace eocal {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

Calibration Truth() {
  return Calibration::FromParameters({0.12, -0.31, 23.4}, Eigen::Vector3d(0.35, -0.22, 0.41), -0.27,
                                     AzimuthConvention::kNorthClockwise);
}

SimulatedSurvey SurveyedTargets(double sigma, std::uint64_t seed) {
  SimulationOptions sim;
  sim.num_targets = 40;
  sim.min_range = 80.0;
  sim.max_range = 900.0;
  sim.angle_noise_arcsec = 2.0;
  sim.range_noise = 0.005;
  sim.position_noise = sigma;
  sim.declare_position_noise = true;
  sim.seed = seed;
  return Simulate(sim, Truth());
}

RefineOptions PlainOptions() {
  RefineOptions o;
  o.loss = LossType::kNone;
  o.sigma_arcsec = 2.0;
  o.sigma_range = 0.005;
  return o;
}

// One observation of the joint problem: theta = (roll, pitch, yaw deg, tx, ty, tz, d deg), the
// target X (a parameter); residuals (az cos el, el and, kRows 3, range) of the reading, whitened.
// The model of conventions.md: p = R^T X - T, R = Rz(yaw) Ry(pitch) Rx(roll), reading (az(p), el(p)
// - d).
template <int kRows>
struct JointReading {
  double az_rad, el_rad, range, sigma_rad, sigma_range;
  template <typename T>
  bool operator()(const T* theta, const T* x, T* r) const {
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T a = theta[0] * kDegToRad, b = theta[1] * kDegToRad, c = theta[2] * kDegToRad;
    // R = Rz(c) Ry(b) Rx(a); p = R^T X - T.
    const T ca = cos(a), sa = sin(a), cb = cos(b), sb = sin(b), cc = cos(c), sc = sin(c);
    const T rm[3][3] = {{cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa},
                        {sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa},
                        {-sb, cb * sa, cb * ca}};
    T p[3];
    for (int i = 0; i < 3; ++i)
      p[i] = rm[0][i] * x[0] + rm[1][i] * x[1] + rm[2][i] * x[2] - theta[3 + i];
    const T h = sqrt(p[0] * p[0] + p[1] * p[1]);
    const T el = atan2(p[2], h);
    T daz = atan2(p[0], p[1]) - az_rad;
    while (daz > T(M_PI)) daz -= T(2 * M_PI);
    while (daz < T(-M_PI)) daz += T(2 * M_PI);
    r[0] = daz * cos(el) / sigma_rad;
    r[1] = (el - theta[6] * kDegToRad - el_rad) / sigma_rad;
    if (kRows == 3) r[2] = (sqrt(h * h + p[2] * p[2]) - range) / sigma_range;
    return true;
  }
};

struct SurveyPrior {
  Eigen::Vector3d surveyed;
  double sigma_h, sigma_v;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int k = 0; k < 3; ++k) r[k] = (x[k] - surveyed[k]) / (k < 2 ? sigma_h : sigma_v);
    return true;
  }
};

// Solves the joint problem from `start`; returns theta and its marginal covariance.
void SolveJoint(const ObservationSet& set, const Calibration& start, double sigma_rad,
                double sigma_range, Eigen::Matrix<double, 7, 1>* theta,
                Eigen::Matrix<double, 7, 7>* covariance) {
  *theta = start.ParameterVector();
  std::vector<Eigen::Vector3d> targets(set.size());
  ceres::Problem problem;
  ceres::ParameterBlockOrdering* ordering = new ceres::ParameterBlockOrdering;
  for (int i = 0; i < set.size(); ++i) {
    const Observation& o = set.observations[i];
    targets[i] = o.target_in_local;
    if (o.has_gimbal_range())
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<JointReading<3>, 3, 7, 3>(
              new JointReading<3>{o.gimbal_az_deg * kDegToRad, o.gimbal_el_deg * kDegToRad,
                                  o.gimbal_range, sigma_rad, sigma_range}),
          nullptr, theta->data(), targets[i].data());
    else
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<JointReading<2>, 2, 7, 3>(
              new JointReading<2>{o.gimbal_az_deg * kDegToRad, o.gimbal_el_deg * kDegToRad,
                                  o.gimbal_range, sigma_rad, sigma_range}),
          nullptr, theta->data(), targets[i].data());
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<SurveyPrior, 3, 3>(new SurveyPrior{
            o.target_in_local, set.reference_sigma_of(i), set.reference_sigma_vertical_of(i)}),
        nullptr, targets[i].data());
    ordering->AddElementToGroup(targets[i].data(), 0);
  }
  ordering->AddElementToGroup(theta->data(), 1);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_SCHUR;
  options.linear_solver_ordering.reset(ordering);
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  ceres::Covariance::Options co;
  ceres::Covariance cov(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {
      {theta->data(), theta->data()}};
  ASSERT_TRUE(cov.Compute(blocks, &problem));
  cov.GetCovarianceBlock(theta->data(), theta->data(), covariance->data());
  // The refinement's covariance is scaled by its variance factor: so is this one.
  const double dof = summary.num_residuals - summary.num_effective_parameters;
  *covariance *= 2.0 * summary.final_cost / dof;
}

TEST(ReferenceSigma, ZeroSigmasGiveTheExactReferencesFitBitForBit) {
  SimulatedSurvey survey = SurveyedTargets(0.02, 5);
  for (double& s : survey.observations.reference_sigma) s = 0.0;
  ObservationSet without = survey.observations;
  without.reference_sigma.clear();
  RefineResult a, b;
  RefineSummary sa, sb;
  Refine(PlainOptions(), survey.observations, &a, &sa);
  Refine(PlainOptions(), without, &b, &sb);
  for (int k = 0; k < kNumParameters; ++k)
    EXPECT_EQ(a.calibration.ParameterVector()[k], b.calibration.ParameterVector()[k]);
  EXPECT_EQ(sa.final_cost, sb.final_cost);
}

// Refines `set` and expects the joint problem's solution, within `estimate_tolerance` of each
// parameter's sigma, and its sigmas, within `sigma_tolerance` relative.
void ExpectTheJointSolution(const ObservationSet& set, const RefineOptions& options,
                            double estimate_tolerance, double sigma_tolerance,
                            const std::string& what) {
  RefineResult result;
  RefineSummary summary;
  Refine(options, set, &result, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  Eigen::Matrix<double, 7, 1> theta;
  Eigen::Matrix<double, 7, 7> covariance;
  SolveJoint(set, result.calibration, 2.0 / 3600 * kDegToRad, 0.005, &theta, &covariance);
  const Eigen::Matrix<double, 7, 1> ours = result.calibration.ParameterVector();
  for (int k = 0; k < kNumParameters; ++k) {
    const double sigma = std::sqrt(covariance(k, k));
    EXPECT_NEAR(ours[k], theta[k], estimate_tolerance * sigma) << ParameterName(k) << what;
    EXPECT_NEAR(std::sqrt(result.covariance(k, k)) / sigma, 1.0, sigma_tolerance)
        << ParameterName(k) << what;
  }
}

// The marginalised fit is the joint problem's solution (to a small fraction of a sigma: the
// marginalisation is exact at the linearisation, with the distance taken from the laser range),
// with its covariance.
TEST(ReferenceSigma, EqualsTheJointProblemWithTargetsAsParameters) {
  for (std::uint64_t seed : {1, 2, 3})
    ExpectTheJointSolution(SurveyedTargets(0.03, seed).observations, PlainOptions(), 0.02, 0.02,
                           " seed " + std::to_string(seed));
}

// Separate horizontal and vertical survey sigmas (the elevation and the range then correlate):
// the joint problem's solution and covariance again, with laser ranges and with angles only.
TEST(ReferenceSigma, SeparateHorizontalAndVerticalSigmasEqualTheJointProblem) {
  for (bool ranges : {true, false}) {
    SimulationOptions sim;
    sim.num_targets = 40;
    sim.min_range = ranges ? 80.0 : 15.0;  // angles only: near, for the translation
    sim.max_range = ranges ? 900.0 : 120.0;
    sim.min_el_deg = -5.0;
    sim.max_el_deg = 60.0;  // elevations where sin E cos E is large
    sim.angle_noise_arcsec = 2.0;
    sim.range_noise = 0.005;
    sim.gimbal_ranges = ranges;
    sim.seed = 21;
    SimulatedSurvey survey = Simulate(sim, Truth());
    std::mt19937 rng(5);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double h = 0.01, v = 0.04;
    for (int i = 0; i < survey.observations.size(); ++i) {
      survey.observations.observations[i].target_in_local +=
          Eigen::Vector3d(h * normal(rng), h * normal(rng), v * normal(rng));
      survey.observations.reference_sigma.push_back(h);
      survey.observations.reference_sigma_vertical.push_back(v);
    }
    RefineOptions options = PlainOptions();
    options.max_translation_sigma_in_range_sigmas = 100.0;  // angles only: tz is 3 range sigmas
    // Angles only the targets are 15-120 m away: the distance from the local origin stands for
    // the distance from the gimbal (0.4 m off), a few 1e-2 sigma.
    ExpectTheJointSolution(survey.observations, options, ranges ? 0.03 : 0.06, 0.03,
                           ranges ? " with ranges" : " angles only");
  }
}

// Ignoring the survey error overstates the fit: the same survey as exact is rejected by the
// global test, declared it is accepted.
TEST(ReferenceSigma, DeclaredSurveyErrorPassesTheGlobalTest) {
  const SimulatedSurvey survey = SurveyedTargets(0.03, 7);
  ObservationSet as_exact = survey.observations;
  as_exact.reference_sigma.clear();
  RefineResult a, b;
  RefineSummary declared, exact;
  Refine(PlainOptions(), survey.observations, &a, &declared);
  Refine(PlainOptions(), as_exact, &b, &exact);
  EXPECT_TRUE(declared.global_test.accepted) << declared.FullReport();
  EXPECT_FALSE(exact.global_test.accepted) << exact.FullReport();
}

// A target surveyed 30 sigma off is its observation's outlier (one observation a target: its
// reading and its survey are one blunder to the tests).
TEST(ReferenceSigma, AMisSurveyedTargetIsTheOutlier) {
  SimulatedSurvey survey = SurveyedTargets(0.02, 11);
  survey.observations.observations[9].target_in_local += Eigen::Vector3d(0.5, -0.4, 0.3);
  RefineResult result;
  RefineSummary summary;
  Refine(PlainOptions(), survey.observations, &result, &summary);
  ASSERT_EQ(summary.num_outliers, 1) << summary.FullReport();
  ASSERT_EQ(result.residuals.size(), survey.observations.observations.size());
  EXPECT_TRUE(result.residuals[9].outlier);
}

// The CSV writer writes what the reader reads: ref_sigma_m, or ref_sigma_h_m and ref_sigma_v_m.
TEST(ReferenceSigma, CsvRoundTrip) {
  for (bool separate : {false, true}) {
    SimulatedSurvey survey = SurveyedTargets(0.02, 3);
    if (separate) survey.observations.reference_sigma_vertical.assign(40, 0.05);
    survey.observations.reference_sigma[7] = 0.0;  // one exact target
    const std::string text = FormatObservationsCsv(survey.observations, CsvWriteOptions());
    EXPECT_NE(text.find(separate ? ",ref_sigma_h_m,ref_sigma_v_m\n" : ",ref_sigma_m\n"),
              std::string::npos);
    const ObservationSet back = ParseObservationsCsv(text, "s.csv", CsvReadOptions());
    ASSERT_EQ(back.reference_sigma.size(), 40u);
    for (int i = 0; i < 40; ++i) {
      EXPECT_EQ(back.reference_sigma_of(i), survey.observations.reference_sigma_of(i));
      EXPECT_EQ(back.reference_sigma_vertical_of(i),
                survey.observations.reference_sigma_vertical_of(i));
    }
    EXPECT_EQ(back.reference_sigma_vertical.empty(), !separate);
  }
}

TEST(ReferenceSigma, SubsetAndAddKeepEachObservationsSigma) {
  ObservationSet set;
  Observation o;
  o.target_in_local = Eigen::Vector3d(100, 200, 10);
  set.Add(o, "a");
  set.Add(o, "b", 0.03);
  set.Add(o, "c");
  ASSERT_EQ(set.reference_sigma.size(), 3u);
  EXPECT_EQ(set.reference_sigma_of(0), 0.0);
  EXPECT_EQ(set.reference_sigma_of(1), 0.03);
  EXPECT_TRUE(set.HasReferenceSigma());
  const ObservationSet part = set.Subset({0, 1, 1});
  ASSERT_EQ(part.reference_sigma.size(), 2u);
  EXPECT_EQ(part.reference_sigma[0], 0.03);
  EXPECT_EQ(part.reference_sigma[1], 0.0);
  set.reference_sigma[2] = -1.0;
  EXPECT_THROW(ValidateObservations(set), Error);
  set.reference_sigma.pop_back();
  EXPECT_THROW(ValidateObservations(set), Error);
}

}  // namespace
}  // namespace eocal
