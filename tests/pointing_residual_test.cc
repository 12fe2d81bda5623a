// The analytic Jacobian of the pointing residuals against automatic differentiation
// (ceres::GradientChecker, in the quaternion's tangent space), and the batched evaluation
// against one autodiff block per observation.
#include "model/pointing_residual.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <random>

#include "eocal/refine.h"
#include "eocal/simulate.h"
#include "estimation/pointing_cost.h"
#include "model/axis_frame.h"
#include "test_support.h"

namespace eocal {
namespace {

class AnalyticCost : public ceres::CostFunction {
 public:
  AnalyticCost(const PointingObservation& o, AzimuthConvention c) : obs_(o), convention_(c) {
    set_num_residuals(NumPointingResiduals(o));
    *mutable_parameter_block_sizes() = {4, 3, 1};
  }
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    double j[3 * 8];
    const int rows =
        EvaluatePointingResidualsAnalytic(obs_, convention_, p[0], p[1], std::cos(p[2][0]),
                                          std::sin(p[2][0]), residuals, jacobians ? j : nullptr);
    if (!jacobians) return true;
    const int offsets[3] = {0, 4, 7}, sizes[3] = {4, 3, 1};
    for (int b = 0; b < 3; ++b) {
      if (!jacobians[b]) continue;
      for (int r = 0; r < rows; ++r)
        for (int c = 0; c < sizes[b]; ++c)
          jacobians[b][r * sizes[b] + c] = j[r * 8 + offsets[b] + c];
    }
    return true;
  }

 private:
  PointingObservation obs_;
  AzimuthConvention convention_;
};

struct AutoCost {
  AutoCost(const PointingObservation& o, AzimuthConvention c) : obs(o), convention(c) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* d, T* r) const {
    EvaluatePointingResiduals(obs, convention, q, t, d, r);
    return true;
  }
  PointingObservation obs;
  AzimuthConvention convention;
};

// A random observation at elevation el_deg (the reading 0.5 deg off the reference; every 7th a
// direction, every 2nd with a laser range).
PointingObservation RandomObservation(int trial, double el_deg, AzimuthConvention convention,
                                      std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PointingObservation o;
  const double range = 50.0 + 2000.0 * (0.5 + 0.5 * u(*rng));
  const double az = 180.0 * u(*rng);
  const Eigen::Vector3d x = range * UnitVectorFromAzEl(az, el_deg, convention);
  for (int k = 0; k < 3; ++k) o.target_in_local[k] = x[k];
  o.reference_is_direction = trial % 7 == 0;
  o.SetGimbalAngles(DegToRad(az + 0.5 * u(*rng)), DegToRad(el_deg + 0.5 * u(*rng)));
  o.has_range = trial % 2 == 0;
  o.gimbal_range = range + u(*rng);
  o.angle_scale = 1e4;
  o.range_scale = 2.0;
  return o;
}

TEST(PointingResidual, AnalyticJacobianMatchesAutoDiffInTangentSpace) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, nullptr};
  ceres::NumericDiffOptions numeric;
  int checked = 0;
  for (auto convention :
       {AzimuthConvention::kNorthClockwise, AzimuthConvention::kXCounterClockwise}) {
    for (int trial = 0; trial < 200; ++trial) {
      const PointingObservation o = RandomObservation(trial, 85.0 * u(rng), convention, &rng);
      Eigen::Vector4d q(1.0, 0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng));
      q.normalize();
      double t[3] = {u(rng), u(rng), u(rng)};
      double d[1] = {0.01 * u(rng)};
      const double* params[3] = {q.data(), t, d};

      AnalyticCost analytic(o, convention);
      ceres::GradientChecker checker(&analytic, &manifolds, numeric);
      ceres::GradientChecker::ProbeResults results;
      EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;

      // And against autodiff exactly (same residuals, same tangent Jacobian).
      ceres::AutoDiffCostFunction<AutoCost, ceres::DYNAMIC, 4, 3, 1> autodiff(
          new AutoCost(o, convention), NumPointingResiduals(o));
      const int n = NumPointingResiduals(o);
      std::vector<double> ra(n), rb(n), ja0(n * 4), ja1(n * 3), ja2(n), jb0(n * 4), jb1(n * 3),
          jb2(n);
      double* jac_a[3] = {ja0.data(), ja1.data(), ja2.data()};
      double* jac_b[3] = {jb0.data(), jb1.data(), jb2.data()};
      ASSERT_TRUE(analytic.Evaluate(params, ra.data(), jac_a));
      ASSERT_TRUE(autodiff.Evaluate(params, rb.data(), jac_b));
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
      quaternion.PlusJacobian(q.data(), plus.data());
      for (int r = 0; r < n; ++r) {
        EXPECT_NEAR(ra[r], rb[r], 1e-9 * (1 + std::abs(rb[r])));
        for (int c = 0; c < 3; ++c) {
          double ta = 0, tb = 0;
          for (int k = 0; k < 4; ++k) {
            ta += ja0[r * 4 + k] * plus(k, c);
            tb += jb0[r * 4 + k] * plus(k, c);
          }
          EXPECT_NEAR(ta, tb, 1e-7 * (1 + std::abs(tb)));
          EXPECT_NEAR(ja1[r * 3 + c], jb1[r * 3 + c], 1e-9 * (1 + std::abs(jb1[r * 3 + c])));
        }
        EXPECT_NEAR(ja2[r], jb2[r], 1e-7 * (1 + std::abs(jb2[r])));
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 400);
}

// The rows of the model with terms (analytic for the point, the direction by 5-dimensional
// automatic differentiation) equal full automatic differentiation of the residual, in the
// quaternion's tangent space and for every other parameter, at random points.
TEST(PointingResidual, TermsRowsMatchAutoDiff) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const ceres::QuaternionManifold quaternion;
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double el = trial % 50 == 0 ? 89.9999999 : 80.0 * u(rng);  // some at the zenith
    const PointingObservation o =
        RandomObservation(trial, el, AzimuthConvention::kNorthClockwise, &rng);
    Eigen::Vector4d q(1.0, 0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng));
    q.normalize();
    double t[3] = {u(rng), u(rng), u(rng)}, d[1] = {0.01 * u(rng)};
    double terms[4] = {1e-4 * u(rng), 1e-4 * u(rng), 1e-4 * u(rng), 1e-4 * u(rng)};
    double range_terms[2] = {0.3 * u(rng), 1e-5 * u(rng)};
    const double* blocks[5] = {q.data(), t, d, terms, range_terms};
    double r[3], j[3 * 14];
    const int rows = internal::EvaluateTermsRows(internal::TermsPoint(blocks), o, r, j);
    ASSERT_EQ(rows, NumPointingResiduals(o));
    // The residuals of a pass without Jacobians (the classifications, the w-tests) are the
    // solve's, to the bit.
    internal::SolverState s;
    std::copy(q.data(), q.data() + 4, s.q), std::copy(t, t + 3, s.t), s.d[0] = d[0];
    std::copy(terms, terms + 4, s.terms), std::copy(range_terms, range_terms + 2, s.range_terms);
    s.with_terms = true;
    double r_at[3];
    ASSERT_EQ(internal::EvaluateAt(o, AzimuthConvention::kNorthClockwise,
                                   internal::EvaluationPoint(s), r_at),
              rows);
    for (int k = 0; k < rows; ++k) EXPECT_EQ(r_at[k], r[k]) << trial;
    // Full automatic differentiation over the 14 ambient parameters.
    using Jet = ceres::Jet<double, 14>;
    Jet xj[14];
    const int sizes[5] = {4, 3, 1, 4, 2};
    int at = 0;
    for (int b = 0; b < 5; ++b)
      for (int c = 0; c < sizes[b]; ++c, ++at) xj[at] = Jet(blocks[b][c], at);
    Jet rj[3];
    EvaluatePointingResidualsWithTerms(o, xj, xj + 4, xj + 7, xj + 8, xj + 12, rj);
    double plus[4 * 3];
    quaternion.PlusJacobian(q.data(), plus);
    for (int k = 0; k < rows; ++k) {
      EXPECT_NEAR(r[k], rj[k].a, 1e-9 * (1 + std::abs(rj[k].a))) << trial;
      for (int c = 0; c < 3; ++c) {  // the quaternion's tangent
        double a = 0, b = 0;
        for (int e = 0; e < 4; ++e) {
          a += j[k * 14 + e] * plus[e * 3 + c];
          b += rj[k].v[e] * plus[e * 3 + c];
        }
        EXPECT_NEAR(a, b, 1e-7 * (1 + std::abs(b))) << trial << " q" << c;
      }
      for (int c = 4; c < 14; ++c)
        EXPECT_NEAR(j[k * 14 + c], rj[k].v[c], 1e-7 * (1 + std::abs(rj[k].v[c])))
            << trial << " column " << c;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

// Refines `set` with `a` (batched) and with one autodiff block per observation: the same
// outliers, cost, parameters and sigmas (to 1e-3 sigma).
void ExpectBatchedEqualsPerObservation(const RefineOptions& a, const ObservationSet& set,
                                       RefineResult* ra, RefineResult* rb) {
  RefineOptions b = a;
  b.evaluation = RefineOptions::Evaluation::kAutoDiffPerObservation;
  RefineSummary sa, sb;
  Refine(a, set, ra, &sa);
  Refine(b, set, rb, &sb);
  EXPECT_EQ(sa.num_outliers, sb.num_outliers);
  EXPECT_NEAR(sa.final_cost, sb.final_cost, 1e-6 * sb.final_cost);
  const auto va = ra->calibration.ParameterVector(), vb = rb->calibration.ParameterVector();
  for (int k = 0; k < 7; ++k) {
    EXPECT_NEAR(va[k], vb[k], 1e-3 * *rb->sigma[k])
        << ParameterName(k) << " " << LossTypeName(a.loss);
    EXPECT_NEAR(*ra->sigma[k], *rb->sigma[k], 1e-3 * *rb->sigma[k]) << ParameterName(k);
  }
}

TEST(PointingResidual, BatchedAndPerObservationRefinementsAgree) {
  SimulationOptions sim;
  sim.num_targets = 150;
  sim.outlier_fraction = 0.1;
  const Calibration truth = Calibration::FromParameters(
      {0.2, -0.1, 5.0}, Eigen::Vector3d(0.3, 0.1, -0.2), 0.04, AzimuthConvention::kNorthClockwise);
  const SimulatedSurvey survey = Simulate(sim, truth);
  for (LossType loss : {LossType::kNone, LossType::kCauchy}) {
    RefineOptions a;
    a.loss = loss;
    a.observations_per_block = 16;
    RefineResult ra, rb;
    ExpectBatchedEqualsPerObservation(a, survey.observations, &ra, &rb);
  }
}

// With axis and range terms the batched blocks (rows by automatic differentiation inside each
// block) give the per-observation fit: the same parameters, terms and sigmas.
TEST(PointingResidual, BatchedAndPerObservationRefinementsWithTermsAgree) {
  SimulationOptions sim;
  sim.num_targets = 200;
  sim.outlier_fraction = 0.05;
  Calibration truth = Calibration::FromParameters({0.2, -0.1, 5.0}, Eigen::Vector3d(0.3, 0.1, -0.2),
                                                  0.04, AzimuthConvention::kNorthClockwise);
  truth.terms.arcsec[kCA] = 20.0;
  truth.terms.arcsec[kNPAE] = -15.0;
  truth.terms.arcsec[kTF] = 8.0;
  truth.terms.arcsec[kTX] = 3.0;
  truth.range_terms.constant_m = 0.4;
  const SimulatedSurvey survey = Simulate(sim, truth);
  RefineOptions a;
  for (int k : {kTermCA, kTermNPAE, kTermTF, kTermTX, kTermRC}) a.terms[k] = true;
  a.observations_per_block = 32;
  RefineResult ra, rb;
  ExpectBatchedEqualsPerObservation(a, survey.observations, &ra, &rb);
  ASSERT_EQ(ra.terms.size(), rb.terms.size());
  ASSERT_EQ(ra.terms.size(), 5u);
  for (size_t k = 0; k < ra.terms.size(); ++k) {
    ASSERT_TRUE(rb.terms[k].sigma.value) << rb.terms[k].name();
    EXPECT_NEAR(ra.terms[k].value, rb.terms[k].value, 1e-3 * *rb.terms[k].sigma.value)
        << rb.terms[k].name();
    EXPECT_NEAR(*ra.terms[k].sigma.value, *rb.terms[k].sigma.value, 1e-3 * *rb.terms[k].sigma.value)
        << rb.terms[k].name();
  }
  // And the fit recovers the simulated terms (within 5 sigma).
  EXPECT_NEAR(ra.terms[0].value, 20.0, 5 * *ra.terms[0].sigma.value);
  EXPECT_NEAR(ra.terms[4].value, 0.4, 5 * *ra.terms[4].sigma.value);
}

// The small-angle atan2 of the residuals agrees with std::atan2 to about an ulp, on both sides of
// its range and beyond it (where it is std::atan2).
TEST(SmallAngleAtan2, AgreesWithStdAtan2) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> log_angle(-12.0, -2.0), log_scale(-6.0, 12.0);
  for (int trial = 0; trial < 200000; ++trial) {
    const double angle = (trial % 2 ? 1.0 : -1.0) * std::pow(10.0, log_angle(rng));
    const double x = std::pow(10.0, log_scale(rng));
    const double y = x * std::tan(angle);
    const double expected = std::atan2(y, x);
    ASSERT_NEAR(internal::SmallAngleAtan2(y, x), expected, 2.5e-16 * std::abs(expected))
        << y << " " << x;
  }
  for (double y : {0.0, -0.0, 1e-3, -1e-3, 1.0000001e-3, 0.5, -3.0}) {
    for (double x : {1.0, -1.0, 0.0}) {
      const double expected = std::atan2(y, x);
      EXPECT_NEAR(internal::SmallAngleAtan2(y, x), expected, 2.5e-16 * std::abs(expected))
          << y << " " << x;
    }
  }
}

// The small-angle cos and sin (of the terms and the elevation's correction) agree with std::cos and
// std::sin to about an ulp, inside their range and at its edges and beyond (where they are std's).
TEST(CosSinOfSmallAngle, AgreesWithStdCosSin) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> log_angle(-12.0, -2.0);
  const auto expect_close = [](double x) {
    double c = 0.0, s = 0.0;
    internal::CosSinOfSmallAngle(x, &c, &s);
    ASSERT_NEAR(c, std::cos(x), 2.3e-16) << x;
    ASSERT_NEAR(s, std::sin(x), 2.3e-16 * std::abs(std::sin(x))) << x;
  };
  for (int trial = 0; trial < 200000; ++trial)
    expect_close((trial % 2 ? 1.0 : -1.0) * std::pow(10.0, log_angle(rng)));
  for (double x : {0.0, -0.0, 1e-2, -1e-2, 1.0000001e-2, 0.3, -2.0}) expect_close(x);
}

}  // namespace
}  // namespace eocal
