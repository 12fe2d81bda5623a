// The tests of lib/src/estimation/pointing_cost.h (the batched cost against the per-observation
// sums).
#include "estimation/pointing_cost.h"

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
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "estimation_fixtures.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

namespace {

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

// A simulated survey, the solver's array of it with every index, and a start away from the truth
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

}  // namespace
}  // namespace internal
}  // namespace eocal
