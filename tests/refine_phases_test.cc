// The refinement's phases, each on its own: the solver state, the batched cost against the
// per-observation sums, the identifiability analysis on plain matrices, which parameters the
// problem builder frees, and the parameter vocabulary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "eocal/parameters.h"
#include "eocal/simulate.h"
#include "eocal/types.h"
#include "estimation/covariance.h"
#include "estimation/identifiability.h"
#include "estimation/initial_guess.h"
#include "estimation/outlier_refit.h"
#include "estimation/pointing_array.h"
#include "estimation/pointing_cost.h"
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "test_support.h"

namespace eocal {
namespace internal {
namespace {

using ::testing::HasSubstr;

Calibration TruthWithTerms() {
  Calibration c = Calibration::FromParameters({0.3, -0.2, 41.0}, Eigen::Vector3d(0.4, -0.1, 0.7),
                                              0.05, AzimuthConvention::kNorthClockwise);
  c.terms.arcsec = {12.0, -7.0, 3.0, 0.5};
  c.range_terms.constant_m = 0.25;
  c.range_terms.scale_ppm = 30.0;
  return c;
}

TEST(SolverState, RoundTripsACalibrationWithItsTerms) {
  const Calibration c = TruthWithTerms();
  const SolverState s = SolverState::FromCalibration(c);
  EXPECT_TRUE(s.with_terms);
  EXPECT_NEAR(s.d[0], DegToRad(0.05), 1e-15);
  EXPECT_NEAR(s.terms[kCA], 12.0 / kArcsecPerRad, 1e-18);
  EXPECT_NEAR(s.range_terms[1], 30e-6, 1e-18);
  const Calibration back = s.ToCalibration(c.convention);
  EXPECT_LT((back.local_from_gimbal - c.local_from_gimbal).norm(), 1e-14);
  EXPECT_LT((back.translation_in_gimbal - c.translation_in_gimbal).norm(), 1e-15);
  EXPECT_NEAR(back.pitch_offset_deg, 0.05, 1e-15);
  for (int k = 0; k < kNumAxisTerms; ++k)
    EXPECT_NEAR(back.terms.arcsec[k], c.terms.arcsec[k], 1e-12);
  EXPECT_NEAR(back.range_terms.scale_ppm, 30.0, 1e-12);
  // The quaternion rotates like the matrix: R^T X through the residual code's convention.
  const double x[3] = {1.0, 2.0, 3.0};
  double out[3];
  RotateByConjugate(s.q, x, out);
  const Eigen::Vector3d expected = c.local_from_gimbal.transpose() * Eigen::Vector3d(1, 2, 3);
  EXPECT_LT((Eigen::Vector3d(out[0], out[1], out[2]) - expected).norm(), 1e-14);
}

// Evaluates a cost at (q, t, d): cost, gradient (ambient, 8) and J^T J (8 x 8).
void EvaluateCost(const ceres::CostFunction& cost, const SolverState& s, double* value,
                  Eigen::Matrix<double, 8, 1>* gradient, Eigen::Matrix<double, 8, 8>* jtj) {
  const int m = cost.num_residuals();
  std::vector<double> r(m), jq(m * 4), jt(m * 3), jd(m);
  const double* params[3] = {s.q, s.t, s.d};
  double* jac[3] = {jq.data(), jt.data(), jd.data()};
  ASSERT_TRUE(cost.Evaluate(params, r.data(), jac));
  Eigen::MatrixXd j(m, 8);
  for (int row = 0; row < m; ++row) {
    for (int c = 0; c < 4; ++c) j(row, c) = jq[row * 4 + c];
    for (int c = 0; c < 3; ++c) j(row, 4 + c) = jt[row * 3 + c];
    j(row, 7) = jd[row];
  }
  const Eigen::Map<Eigen::VectorXd> rv(r.data(), m);
  *value = 0.5 * rv.squaredNorm();
  *gradient = j.transpose() * rv;
  *jtj = j.transpose() * j;
}

// The solver's view of every observation of `set` into *obs (5 arcsec, 0.3 m, ranges), and a
// block's indices of them all.
std::shared_ptr<std::vector<int>> ViewOfAll(const ObservationSet& set, PointingArray* obs) {
  const int n = set.size();
  for (int i = 0; i < n; ++i)
    obs->Emplace(i, MakePointingObservation(set.observations[i], 5.0 / kArcsecPerRad, 0.3, true));
  auto all = std::make_shared<std::vector<int>>(n);
  for (int i = 0; i < n; ++i) (*all)[i] = i;
  return all;
}

// A simulated survey, the solver's array of it with every index, and a start away from the truth
// (so that the gradient is not zero).
struct SolverFixture {
  SolverFixture(const Calibration& truth, const SimulationOptions& sim)
      : survey(Simulate(sim, truth)),
        obs(survey.observations.size()),
        all(ViewOfAll(survey.observations, &obs)),
        start(truth) {
    start.translation_in_gimbal.x() += 0.5;
  }
  const SimulatedSurvey survey;
  PointingArray obs;
  const std::shared_ptr<std::vector<int>> all;
  Calibration start;
};

SimulationOptions Targets(int num_targets) {
  SimulationOptions sim;
  sim.num_targets = num_targets;
  return sim;
}

TEST(BatchedPointingCost, CostGradientAndNormalMatrixEqualThePerObservationSums) {
  Calibration truth = TruthWithTerms();
  truth.terms = AxisTerms();
  truth.range_terms = RangeTerms();
  SimulationOptions sim = Targets(150);
  sim.outlier_fraction = 0.1;  // some large residuals, where the robust loss matters
  SolverFixture f(truth, sim);
  const SimulatedSurvey& survey = f.survey;
  const int n = survey.observations.size();
  PointingArray& obs = f.obs;
  const auto& all = f.all;
  Calibration start = f.start;
  start.pitch_offset_deg += 0.01;
  const SolverState s = SolverState::FromCalibration(start);
  for (LossType type : {LossType::kNone, LossType::kCauchy}) {
    std::unique_ptr<ceres::LossFunction> loss = MakeLoss(type, 3.0);
    const BatchedPointingCost batched(&obs, all, survey.observations.convention, loss.get());
    double value = 0;
    Eigen::Matrix<double, 8, 1> g;
    Eigen::Matrix<double, 8, 8> jtj;
    EvaluateCost(batched, s, &value, &g, &jtj);
    // The sums over per-observation autodiff costs, with the loss applied as Ceres does for the
    // cost and with IRLS weights rho' for the gradient and the Gauss-Newton matrix.
    double sum_value = 0;
    Eigen::Matrix<double, 8, 1> sum_g = Eigen::Matrix<double, 8, 1>::Zero();
    Eigen::Matrix<double, 8, 8> sum_jtj = Eigen::Matrix<double, 8, 8>::Zero();
    for (int i = 0; i < n; ++i) {
      std::unique_ptr<ceres::CostFunction> one(
          MakePointingCost(obs[i], survey.observations.convention));
      double v;
      Eigen::Matrix<double, 8, 1> gi;
      Eigen::Matrix<double, 8, 8> ji;
      EvaluateCost(*one, s, &v, &gi, &ji);
      double rho[3] = {2 * v, 1.0, 0.0};
      if (loss) loss->Evaluate(2 * v, rho);
      sum_value += 0.5 * rho[0];
      sum_g += rho[1] * gi;
      sum_jtj += rho[1] * ji;
    }
    EXPECT_NEAR(value, sum_value, 1e-9 * sum_value) << LossTypeName(type);
    EXPECT_LT((g - sum_g).norm(), 1e-8 * sum_g.norm()) << LossTypeName(type);
    EXPECT_LT((jtj - sum_jtj).norm(), 1e-8 * sum_jtj.norm()) << LossTypeName(type);
  }
}

// With the range terms held, a terms block leaves their rows of the normal matrix zero: the same
// cost, and the same gradient and Gauss-Newton matrix over the other 12 parameters, as the block
// over all 14.
TEST(BatchedPointingCost, RangeTermsHeldGiveTheSameCostAndRowsOverTheOthers) {
  SolverFixture f(TruthWithTerms(), Targets(150));
  SolverState s = SolverState::FromCalibration(f.start);
  const double* params[5] = {s.q, s.t, s.d, s.terms, s.range_terms};
  const int sizes[5] = {4, 3, 1, 4, 2};
  Eigen::MatrixXd j[2];
  Eigen::VectorXd r[2];
  int k = 0;
  for (BatchedModel model : {BatchedModel::kTerms, BatchedModel::kTermsRangeHeld}) {
    const BatchedPointingCost c(&f.obs, f.all, f.survey.observations.convention, nullptr, nullptr,
                                model);
    const int m = c.num_residuals();
    std::vector<std::vector<double>> jb(5);
    double* jac[5];
    for (int b = 0; b < 5; ++b) jb[b].resize(m * sizes[b]), jac[b] = jb[b].data();
    r[k].resize(m);
    ASSERT_TRUE(c.Evaluate(params, r[k].data(), jac));
    j[k].resize(m, 14);
    for (int row = 0, col = 0; row < m; ++row, col = 0)
      for (int b = 0; b < 5; ++b)
        for (int e = 0; e < sizes[b]; ++e) j[k](row, col++) = jb[b][row * sizes[b] + e];
    ++k;
  }
  EXPECT_NEAR(r[0].squaredNorm(), r[1].squaredNorm(), 1e-12 * r[0].squaredNorm());
  const Eigen::VectorXd g0 = (j[0].transpose() * r[0]).head(12);
  const Eigen::VectorXd g1 = j[1].transpose() * r[1];
  EXPECT_LT((g0 - g1.head(12)).norm(), 1e-9 * g0.norm());
  EXPECT_EQ(g1.tail(2).norm(), 0.0);
  const Eigen::MatrixXd n0 = (j[0].transpose() * j[0]).topLeftCorner(12, 12);
  const Eigen::MatrixXd n1 = j[1].transpose() * j[1];
  EXPECT_LT((n0 - n1.topLeftCorner(12, 12)).norm(), 1e-9 * n0.norm());
  EXPECT_EQ(j[1].rightCols(2).norm(), 0.0);
}

// The cache: a point within a negligible step of an evaluated one is served by its linearization
// (the same cost, gradient and Gauss-Newton matrix as a full evaluation, to rounding), the older
// of two evaluated points is still served, and a point farther away is evaluated in full.
TEST(BatchedPointingCost, CachedLinearizationEqualsAFullEvaluation) {
  SolverFixture f(TruthWithTerms(), Targets(200));
  const PointingArray& obs = f.obs;
  const auto& all = f.all;
  const AzimuthConvention conv = f.survey.observations.convention;
  SolverState a = SolverState::FromCalibration(f.start);
  SolverState near = a, edge = a, far = a;
  near.t[0] += 3e-11;  // within the linearization step (1e-9 of the parameters)
  near.d[0] += 2e-11;
  edge.t[0] += 8e-10;  // near its edge: the linearization still within rounding of the cost
  edge.d[0] -= 5e-10;
  far.t[0] += 1e-6;
  auto shared = std::make_shared<BatchedCache>();
  const BatchedPointingCost cached(&obs, all, conv, nullptr, shared);
  double v[3];
  Eigen::Matrix<double, 8, 1> g[3];
  Eigen::Matrix<double, 8, 8> jtj[3];
  EvaluateCost(cached, a, &v[0], &g[0], &jtj[0]);
  for (const SolverState* s : {&near, &far, &a, &near, &edge}) {
    EvaluateCost(cached, *s, &v[1], &g[1], &jtj[1]);
    const BatchedPointingCost fresh(&obs, all, conv, nullptr);
    EvaluateCost(fresh, *s, &v[2], &g[2], &jtj[2]);
    EXPECT_NEAR(v[1], v[2], 1e-13 * v[2]);
    EXPECT_LT((g[1] - g[2]).norm(), 1e-9 * g[2].norm());
    EXPECT_LT((jtj[1] - jtj[2]).norm(), 1e-9 * jtj[2].norm());
  }
  // The far point was a full evaluation: its cost differs from the start's as it should.
  EvaluateCost(cached, far, &v[1], &g[1], &jtj[1]);
  EXPECT_GT(std::abs(v[1] - v[0]), 1e-9 * v[0]);
  // A new cost object handed the same cache serves the cached points (ProblemBuilder's reuse).
  const BatchedPointingCost reused(&obs, all, conv, nullptr, shared);
  EvaluateCost(reused, a, &v[1], &g[1], &jtj[1]);
  EXPECT_EQ(v[1], v[0]);
}

TEST(Identifiability, FindsTheNullSpaceOfAPlainMatrix) {
  // Three coordinates; the second and third always act together (equal columns): one null
  // direction (0, 1, -1) / sqrt 2, rank 2.
  Eigen::MatrixXd j(5, 3);
  j << 1, 2, 2, 0, 1, 1, 3, -1, -1, 1, 0, 0, 2, 5, 5;
  const IdentifiabilityAnalysis a =
      AnalyzeIdentifiability(j.transpose() * j, {"a", "b", "c"}, 1e-8);
  EXPECT_EQ(a.rank, 2);
  ASSERT_EQ(a.null_vectors.size(), 1u);
  EXPECT_NEAR(std::abs(a.null_vectors[0][1]), std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(a.null_vectors[0][1] + a.null_vectors[0][2], 0.0, 1e-9);
  EXPECT_NEAR(a.null_vectors[0][0], 0.0, 1e-9);
  ASSERT_EQ(a.undetermined.size(), 1u);
  EXPECT_THAT(a.undetermined[0], HasSubstr(" b"));
  EXPECT_THAT(a.undetermined[0], HasSubstr(" c"));
  EXPECT_THAT(a.undetermined[0], ::testing::Not(HasSubstr(" a")));
  EXPECT_TRUE(a.IsCoordinateDetermined(0));
  EXPECT_FALSE(a.IsCoordinateDetermined(1));
  EXPECT_TRUE(a.IsEstimable(Eigen::Vector3d(0, 1, 1)));   // b + c is determined
  EXPECT_FALSE(a.IsEstimable(Eigen::Vector3d(0, 1, 0)));  // b alone is not
}

TEST(Identifiability, ScalesColumnsAndFlagsWeakCombinations) {
  // Full rank but badly scaled columns (1e6 apart) are fine after scaling.
  Eigen::Matrix2d n;
  n << 1e12, 0, 0, 1;
  EXPECT_EQ(AnalyzeIdentifiability(n, {"big", "small"}, 1e-8).rank, 2);
  // Two nearly parallel columns: determined, but weakly (relative singular value ~1e-5).
  Eigen::MatrixXd j(3, 2);
  j << 1, 1, 1, 1 + 2e-5, 1, 1;
  const IdentifiabilityAnalysis a = AnalyzeIdentifiability(j.transpose() * j, {"x", "y"}, 1e-8);
  EXPECT_EQ(a.rank, 2);
  ASSERT_EQ(a.weak_singular_values.size(), 1u);
  EXPECT_LT(a.weak_singular_values[0], 1e-4);
  // An all-zero column is a null direction of its own.
  Eigen::Matrix2d z;
  z << 4, 0, 0, 0;
  const IdentifiabilityAnalysis b = AnalyzeIdentifiability(z, {"x", "dead"}, 1e-8);
  EXPECT_EQ(b.rank, 1);
  EXPECT_FALSE(b.IsCoordinateDetermined(1));
}

TEST(ProblemBuilder, FreesExactlyWhatIsNotHeld) {
  RefineOptions options;
  options.fixed.translation[1] = true;
  options.terms[kTermCA] = options.terms[kTermRS] = options.terms[kTermTF] = true;
  options.fixed.terms[kTermTF] = true;
  PointingArray obs(0);
  SolverState state;
  state.with_terms = true;
  const ProblemBuilder builder(options, obs, AzimuthConvention::kNorthClockwise, false);
  const Tangent t = builder.FreeTangent(&state);
  EXPECT_THAT(t.names, ::testing::ElementsAre(
                           "rotation about local x (East)", "rotation about local y (North)",
                           "rotation about local z (Up)", "tx", "tz", "pitch_offset", "RS", "CA"));
  // Directions only: no translation at all.
  const ProblemBuilder directions(options, obs, AzimuthConvention::kNorthClockwise, true);
  EXPECT_EQ(directions.FreeTangent(&state).size(), 6);
}

void FillPointing(const ObservationSet& set, double sigma_arcsec, PointingArray* obs) {
  for (int i = 0; i < set.size(); ++i)
    obs->Emplace(
        i, MakePointingObservation(set.observations[i], sigma_arcsec / kArcsecPerRad, 0.3, true));
}

// A view gives what MakePointingObservation() gives, bit for bit, whether every observation has
// one weight (the scales stored once) or not (stored per observation), on one thread or two.
TEST(PointingArray, ViewEqualsMakePointingObservationWithUniformAndMixedWeights) {
  SimulationOptions sim;
  sim.num_targets = 25000;  // more than one chunk of 10,000 on two threads
  const SimulatedSurvey survey = Simulate(sim, TruthWithTerms());
  for (const bool mixed : {false, true}) {
    ObservationSet set = survey.observations;
    // Mixed: another weight and a masked observation in the second chunk only.
    if (mixed) {
      set.observations[17000].weight = 2.5;
      set.observations[24000].weight = 0.0;
    }
    for (const int threads : {1, 2}) {
      SCOPED_TRACE(std::string(mixed ? "mixed" : "uniform") + " weights, " +
                   std::to_string(threads) + " thread(s)");
      const std::unique_ptr<PointingArray> view =
          PointingArray::View(set.observations, 4e-5, 0.3, true, 1.25, threads);
      ASSERT_EQ(view->size(), set.observations.size());
      for (size_t i = 0; i < set.observations.size(); ++i) {
        const PointingObservation a = (*view)[i];
        const PointingObservation b =
            MakePointingObservation(set.observations[i], 4e-5, 0.3, true, 1.25);
        ASSERT_EQ(a.angle_scale, b.angle_scale) << i;
        ASSERT_EQ(a.range_scale, b.range_scale) << i;
        ASSERT_EQ(a.cos_az, b.cos_az) << i;
        ASSERT_EQ(a.sin_el, b.sin_el) << i;
        ASSERT_EQ(a.gimbal_range, b.gimbal_range) << i;
      }
      if (mixed) {
        EXPECT_EQ((*view)[24000].angle_scale, 0.0);
      }
    }
  }
}

TEST(InitialGuess, ClosedFormIsExactOnCleanDataAndRobustAgainstOutliers) {
  const Calibration truth = Calibration::FromParameters(
      {0.4, -0.3, 25.0}, Eigen::Vector3d(0.5, 0.2, -0.3), 0.0, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 100;
  sim.angle_noise_arcsec = 0.0;
  sim.range_noise = 0.0;
  const SimulatedSurvey clean = Simulate(sim, truth);
  RefineOptions options;
  options.loss = LossType::kNone;  // the plain closed form first
  std::string description;
  PointingArray clean_obs(clean.observations.size());
  FillPointing(clean.observations, 5, &clean_obs);
  const Calibration guess =
      ComputeInitialGuess(options, clean.observations, clean_obs,
                          WeightNormalization(clean.observations), &description);
  EXPECT_LT((guess.local_from_gimbal - truth.local_from_gimbal).norm(), 1e-9);
  EXPECT_LT((guess.translation_in_gimbal - truth.translation_in_gimbal).norm(), 1e-6);
  EXPECT_THAT(description, HasSubstr("laser ranges"));
  // 20% gross outliers of up to 2 deg: the plain closed form is pulled away, the reweighted one
  // stays within a few arcsec of the truth.
  sim.outlier_fraction = 0.2;
  sim.outlier_size_deg = 2.0;
  sim.angle_noise_arcsec = 2.0;
  const SimulatedSurvey dirty = Simulate(sim, truth);
  PointingArray obs(dirty.observations.size());
  FillPointing(dirty.observations, 2, &obs);
  const double scale = WeightNormalization(dirty.observations);
  const Calibration plain =
      ComputeInitialGuess(options, dirty.observations, obs, scale, &description);
  options.loss = LossType::kCauchy;
  const Calibration robust =
      ComputeInitialGuess(options, dirty.observations, obs, scale, &description);
  EXPECT_THAT(description, HasSubstr("reweighted"));
  const double plain_error =
      RadToDeg(Eigen::AngleAxisd(plain.local_from_gimbal.transpose() * truth.local_from_gimbal)
                   .angle()) *
      3600;
  const double robust_error =
      RadToDeg(Eigen::AngleAxisd(robust.local_from_gimbal.transpose() * truth.local_from_gimbal)
                   .angle()) *
      3600;
  EXPECT_LT(robust_error, 10.0);
  EXPECT_LT(robust_error * 5, plain_error);
}

TEST(OutlierRefit, ClassificationFlagsThePlantedOutliers) {
  const Calibration truth = Calibration::FromParameters(
      {0.4, -0.3, 25.0}, Eigen::Vector3d(0.5, 0.2, -0.3), 0.02, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 300;
  sim.outlier_fraction = 0.1;
  const SimulatedSurvey survey = Simulate(sim, truth);
  PointingArray obs(survey.observations.size());
  FillPointing(survey.observations, 5, &obs);
  RefineOptions options;
  RefineResult result;
  RefineSummary summary;
  std::vector<bool> use(obs.size(), true);
  const int changed = ClassifyOutliers(
      options, obs, survey.observations.convention, SolverState::FromCalibration(truth),
      std::vector<bool>(obs.size(), true), &use, &result, &summary);
  int planted = 0;
  for (size_t i = 0; i < use.size(); ++i) {
    planted += survey.is_outlier[i];
    EXPECT_EQ(!use[i], static_cast<bool>(survey.is_outlier[i])) << i;
  }
  EXPECT_EQ(changed, planted);
  EXPECT_EQ(summary.num_outliers, planted);
  // At the truth the inliers' whitened residuals are unit normal: the robust scale is about 1.
  EXPECT_NEAR(summary.robust_scale, 1.0, 0.15);
}

// The classification after a refit takes the inliers' residuals from what the refit's passes
// noted: the same largest components and robust scale as a full RobustScale() pass, bit for bit;
// blocks whose record is stale (another epoch, another point) are evaluated again.
TEST(OutlierRefit, RecordedResidualsEqualAFullPass) {
  const Calibration truth = Calibration::FromParameters(
      {0.4, -0.3, 25.0}, Eigen::Vector3d(0.5, 0.2, -0.3), 0.02, AzimuthConvention::kNorthClockwise);
  SimulationOptions sim;
  sim.num_targets = 6000;  // several blocks of observations_per_block, a sample stride of 1
  sim.outlier_fraction = 0.1;
  const SimulatedSurvey survey = Simulate(sim, truth);
  PointingArray obs(survey.observations.size());
  FillPointing(survey.observations, 5, &obs);
  const AzimuthConvention c = survey.observations.convention;
  RefineOptions options;
  options.observations_per_block = 500;
  const ProblemBuilder builder(options, obs, c, false);
  std::vector<bool> use(obs.size());
  for (size_t i = 0; i < use.size(); ++i) use[i] = !survey.is_outlier[i];
  std::vector<double> noted(obs.size(), -1.0);
  auto record = std::make_shared<ResidualRecord>(&noted, static_cast<int>(obs.size()));
  // From a start off the solution: a full step, then a negligible one served by the cache, so
  // that the solve ends where its passes last noted the inliers.
  Calibration start = truth;
  start.translation_in_gimbal += Eigen::Vector3d(0.01, -0.02, 0.01);
  start.pitch_offset_deg += 0.002;
  SolverState state = SolverState::FromCalibration(start);
  RefineSummary summary;
  const std::unique_ptr<ceres::Problem> problem =
      builder.BuildAndSolve(&state, use, nullptr, &summary, false, record);
  std::vector<double> full;
  const double expected = RobustScale(obs, c, state, 2, &full);
  EXPECT_EQ(RobustScaleFromRecord(obs, c, state, *problem, 2, record.get()), expected);
  EXPECT_EQ(noted, full);
  // A solve's last candidate may be evaluated and rejected: the solve ends at the point before.
  // What the passes noted there stays in the other slot, and each slot is read where its values
  // are: round 0, a pass at another point fills the other slot; round 1, one more point evicts
  // the solution from the cache and a pass at it notes it in the other slot.
  const SolverState solution = state;
  const auto evaluate_at = [&](double dx) {
    state = solution;
    state.t[0] += dx;
    double cost = 0.0;
    ASSERT_TRUE(
        problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr));
    state = solution;
  };
  const auto slots = [&] {
    std::vector<ceres::ResidualBlockId> blocks;
    problem->GetResidualBlocks(&blocks);
    std::vector<int> out;
    for (ceres::ResidualBlockId id : blocks)
      out.push_back(
          dynamic_cast<const BatchedPointingCost*>(problem->GetCostFunctionForResidualBlock(id))
              ->RecordedSlotAt(state));
    return out;
  };
  std::vector<int> slots_of_round[2];
  for (int round = 0; round < 2; ++round) {
    if (round == 0) {
      evaluate_at(1e-3);
    } else {
      evaluate_at(2e-3), evaluate_at(0.0);
    }
    slots_of_round[round] = slots();
    // Slot 0 is `noted` itself: in the round where a block's solution is in slot 1, its slot 0
    // holds the other point's values, which the classification must replace.
    EXPECT_EQ(RobustScaleFromRecord(obs, c, state, *problem, 2, record.get()), expected);
    EXPECT_EQ(noted, full);
  }
  ASSERT_EQ(slots_of_round[0].size(), slots_of_round[1].size());
  for (size_t b = 0; b < slots_of_round[0].size(); ++b) {
    EXPECT_GE(slots_of_round[0][b], 0);
    EXPECT_EQ(slots_of_round[0][b] + slots_of_round[1][b], 1) << b;
  }
  // The inliers are taken from the record (either slot), not evaluated again: marks left in it
  // stay, and the outliers are evaluated.
  for (size_t i = 0; i < obs.size(); ++i) noted[i] = record->largest_1[i] = -5.0;
  (void)RobustScaleFromRecord(obs, c, state, *problem, 1, record.get());
  for (size_t i = 0; i < obs.size(); ++i) EXPECT_EQ(noted[i], use[i] ? -5.0 : full[i]) << i;
  noted = full;
  // After the epoch moves on (the classification normalized the record in place), nothing is
  // taken from it: a scrambled record is rewritten whole.
  ++record->epoch;
  std::fill(noted.begin(), noted.end(), 123.0);
  for (float& v : record->sample)
    if (!std::isnan(v)) v = 7.0f;
  std::fill_n(record->sample_1.get(), record->sample_size, 7.0f);
  EXPECT_EQ(RobustScaleFromRecord(obs, c, state, *problem, 2, record.get()), expected);
  EXPECT_EQ(noted, full);
  // At another point than the one noted, every observation is evaluated there.
  SolverState moved = state;
  moved.t[0] += 1e-3;
  std::vector<double> at_moved;
  const double expected_moved = RobustScale(obs, c, moved, 1, &at_moved);
  EXPECT_EQ(RobustScaleFromRecord(obs, c, moved, *problem, 1, record.get()), expected_moved);
  EXPECT_EQ(noted, at_moved);
}

TEST(Covariance, TangentMapsToTheReportedParameters) {
  // At the identity a tangent step delta about local x/y/z (Ceres' quaternion manifold:
  // q <- [cos |delta|, sin |delta| delta/|delta|] q, a rotation by 2 |delta|) changes
  // roll/pitch/yaw by 2 rad per unit; the translation maps 1:1, the pitch offset rad -> deg.
  SolverState state;
  RefineOptions options;
  PointingArray obs(0);
  const ProblemBuilder builder(options, obs, AzimuthConvention::kNorthClockwise, false);
  const Tangent t = builder.FreeTangent(&state);
  const Eigen::MatrixXd g = TangentToParameters(state, t, AzimuthConvention::kNorthClockwise);
  ASSERT_EQ(g.cols(), 7);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(7, 7);
  expected.block<3, 3>(0, 0) = 2 * kDegPerRad * Eigen::Matrix3d::Identity();
  expected.block<3, 3>(3, 3) = Eigen::Matrix3d::Identity();
  expected(6, 6) = kDegPerRad;
  EXPECT_LT((g - expected).norm(), 1e-5);
}

TEST(RefineSummary, ReportsTermsInTheirUnitsAndTheReasons) {
  RefineSummary summary;
  summary.converged = true;
  TermEstimate rc;
  rc.term = kTermRC;
  rc.value = 0.25;
  rc.sigma.value = 0.05;
  TermEstimate tf;
  tf.term = kTermTF;
  tf.value = 1.5;
  tf.sigma.reason = "held fixed";
  TermEstimate tx;  // tiny: significant digits, not four zero decimals
  tx.term = kTermTX;
  tx.value = -4.516e-7;
  tx.sigma.value = 3.696e-7;
  summary.terms = {rc, tf, tx};
  const std::string report = summary.FullReport();
  EXPECT_THAT(report, HasSubstr("RC = 0.2500 +- 0.0500 m (t = 5.0)"));
  EXPECT_THAT(report, HasSubstr("TF = 1.5000 arcsec (held fixed)"));
  EXPECT_THAT(report, HasSubstr("TX = -4.52e-07 +- 3.7e-07 arcsec (t = -1.2)"));
  EXPECT_THAT(summary.BriefReport(), HasSubstr("converged"));
}

TEST(Parameters, OneVocabularyForNamesUnitsAndLists) {
  EXPECT_STREQ(ParameterName(kPitchOffset), "pitch_offset");
  EXPECT_STREQ(InfoOfParameter(kRoll).json_key, "roll_deg");
  EXPECT_STREQ(InfoOfTerm(kTermRC).unit, "m");
  EXPECT_STREQ(InfoOfTerm(kTermRS).unit, "ppm");
  EXPECT_STREQ(InfoOfTerm(kTermNPAE).unit, "arcsec");
  for (int k = 0; k < kNumAxisTerms; ++k) EXPECT_STREQ(TermName(k), AxisTermName(k));
  EXPECT_EQ(FindTerm("npae"), kTermNPAE);
  EXPECT_EQ(FindTerm("IA"), -1);
  TermSet terms;
  std::string error;
  ASSERT_TRUE(ParseTermList(" ca ,RC", &terms, &error)) << error;
  EXPECT_TRUE(terms[kTermCA] && terms[kTermRC] && !terms[kTermRS]);
  EXPECT_FALSE(ParseTermList("CA,XY", &terms, &error));
  EXPECT_THAT(error, HasSubstr("CA, NPAE, TF, TX, RC, RS"));
  FixedParameters fixed;
  ASSERT_TRUE(fixed.Parse("Rotation, ty, ca, rs", &error)) << error;
  EXPECT_TRUE(fixed.rotation && fixed.translation[1] && !fixed.translation[0]);
  EXPECT_TRUE(fixed.terms[kTermCA] && fixed.terms[kTermRS] && !fixed.terms[kTermRC]);
  EXPECT_TRUE(fixed.IsFixed(kYaw) && fixed.IsFixed(kTy) && !fixed.IsFixed(kPitchOffset));
  EXPECT_FALSE(fixed.Parse("yaw", &error));
  EXPECT_THAT(error, HasSubstr(FixableNamesText()));
  EXPECT_FALSE(fixed.Parse("IE", &error));
  EXPECT_THAT(error, HasSubstr("already one of the 7 parameters"));
}

TEST(Types, EveryNameParsesBackToItsEnum) {
  for (LossType l : {LossType::kNone, LossType::kHuber, LossType::kCauchy, LossType::kSoftL1,
                     LossType::kArctan, LossType::kTukey}) {
    LossType back = LossType::kNone;
    ASSERT_TRUE(ParseLossType(LossTypeName(l), &back));
    EXPECT_EQ(back, l);
    EXPECT_THAT(LossTypeNamesText(), HasSubstr(LossTypeName(l)));
  }
  for (Method m : {Method::kSvd, Method::kPaper, Method::kCeres}) {
    Method back = Method::kSvd;
    ASSERT_TRUE(ParseMethod(MethodName(m), &back));
    EXPECT_EQ(back, m);
  }
  AzimuthConvention c;
  EXPECT_TRUE(ParseAzimuthConvention("x_ccw", &c));
  EXPECT_EQ(c, AzimuthConvention::kXCounterClockwise);
  EXPECT_FALSE(ParseAzimuthConvention("south", &c));
  LossType l;
  EXPECT_FALSE(ParseLossType("Cauchy", &l));
}

}  // namespace
}  // namespace internal
}  // namespace eocal

namespace eocal {
namespace internal {
namespace {

TEST(MedianOfNonNegative, EqualsNthElementOnTiesZerosAndWideRanges) {
  std::mt19937 rng(7);
  std::exponential_distribution<float> spread(1.0f);
  for (int size : {0, 1, 2, 3, 10, 1001, 32767, 32768, 60000}) {
    for (int kind = 0; kind < 4; ++kind) {
      std::vector<float> v(size);
      for (float& x : v) {
        x = kind == 0   ? spread(rng)                                    // continuous
            : kind == 1 ? static_cast<float>(rng() % 5)                  // ties, zeros
            : kind == 2 ? std::ldexp(spread(rng), rng() % 60 - 30)       // many decades
                        : 1.0f + static_cast<float>(rng() % 3) * 1e-7f;  // one bin
      }
      std::vector<float> sorted = v;
      const float expected =
          size == 0 ? 0.0f
                    : (std::nth_element(sorted.begin(), sorted.begin() + size / 2, sorted.end()),
                       sorted[size / 2]);
      EXPECT_EQ(MedianOfNonNegative(v), expected) << "size " << size << " kind " << kind;
    }
  }
  EXPECT_EQ(MedianOfNonNegative({std::numeric_limits<float>::infinity(), 1.0f, 2.0f}), 2.0f);
  EXPECT_EQ(MedianOfNonNegative({-0.0f, 1.0f, 0.0f, -0.0f, 3.0f}), 0.0f);  // -0 is 0
}

}  // namespace
}  // namespace internal
}  // namespace eocal
