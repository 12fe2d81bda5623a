#include "eocal/closed_form.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "test_support.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

constexpr double kExact = 1e-12;

struct PointSets {
  Eigen::Matrix3Xd gimbal, local;
  Eigen::VectorXd weights;
};

PointSets MakePoints(const Eigen::Matrix3d& r, const Eigen::Vector3d& t, int n, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  PointSets s;
  s.gimbal.resize(3, n);
  s.local.resize(3, n);
  s.weights = Eigen::VectorXd::Ones(n);
  for (int i = 0; i < n; ++i) {
    s.gimbal.col(i) = Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
    s.local.col(i) = r * (s.gimbal.col(i) + t);  // eq. 2's model
  }
  return s;
}

TEST(ClosedForm, RecoversRandomRotationsAndTranslationsExactly) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> t(-10.0, 10.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d r = eocal_test::RandomRotation(&rng);
    const Eigen::Vector3d tt(t(rng), t(rng), t(rng));
    const PointSets s = MakePoints(r, tt, 3 + trial % 20, &rng);
    Eigen::Matrix3d r_est;
    Eigen::Vector3d t_est;
    ClosedFormSummary summary;
    AlignPointSets(ClosedFormOptions(), s.gimbal, s.local, s.weights, &r_est, &t_est, &summary);
    EXPECT_LT((r_est - r).norm(), kExact) << "trial " << trial;
    EXPECT_LT((t_est - tt).norm(), 1e-10) << "trial " << trial;
    // With 3 points (coplanar) the plain V U^T may be a reflection: the guard fixes it.
    if (s.gimbal.cols() > 3) {
      EXPECT_FALSE(summary.reflection_corrected);
    }
  }
}

TEST(ClosedForm, ReflectionIsGuarded) {
  // Mirror images with noise: the plain V U^T is a reflection.
  std::mt19937 rng(1);
  PointSets s = MakePoints(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 10, &rng);
  s.local.row(2) *= -1.0;  // reflect through the xy plane
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  ClosedFormSummary summary;
  AlignPointSets(ClosedFormOptions(), s.gimbal, s.local, s.weights, &r, &t, &summary);
  EXPECT_TRUE(summary.reflection_corrected);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);

  ClosedFormOptions paper_like;
  paper_like.allow_reflection = true;
  AlignPointSets(paper_like, s.gimbal, s.local, s.weights, &r, &t, &summary);
  EXPECT_NEAR(r.determinant(), -1.0, 1e-12);
}

TEST(ClosedForm, WeightsChangeTheAnswerAsTheyShould) {
  std::mt19937 rng(9);
  const Eigen::Matrix3d truth = eocal_test::RandomRotation(&rng);
  PointSets s = MakePoints(truth, Eigen::Vector3d(1, 2, 3), 12, &rng);
  s.local.col(0) += Eigen::Vector3d(30.0, -20.0, 10.0);  // one gross error
  Eigen::Matrix3d r_equal, r_down, r_drop;
  Eigen::Vector3d t_equal, t_down, t_drop;
  AlignPointSets(ClosedFormOptions(), s.gimbal, s.local, s.weights, &r_equal, &t_equal, nullptr);
  Eigen::VectorXd w = s.weights;
  w[0] = 1e-9;
  AlignPointSets(ClosedFormOptions(), s.gimbal, s.local, w, &r_down, &t_down, nullptr);
  // Down-weighting the bad point brings the estimate back to the truth.
  EXPECT_GT((r_equal - truth).norm(), 1e-3);
  EXPECT_LT((r_down - truth).norm(), 1e-7);
  // Integer weights act as repeated points.
  Eigen::Matrix3Xd g2(3, 13), l2(3, 13);
  g2 << s.gimbal, s.gimbal.col(5);
  l2 << s.local, s.local.col(5);
  Eigen::VectorXd w2 = Eigen::VectorXd::Ones(12);
  w2[5] = 2.0;
  Eigen::Matrix3d r_a, r_b;
  Eigen::Vector3d t_a, t_b;
  AlignPointSets(ClosedFormOptions(), s.gimbal, s.local, w2, &r_a, &t_a, nullptr);
  AlignPointSets(ClosedFormOptions(), g2, l2, Eigen::VectorXd::Ones(13), &r_b, &t_b, nullptr);
  EXPECT_LT((r_a - r_b).norm(), 1e-12);
  EXPECT_LT((t_a - t_b).norm(), 1e-10);
  (void)r_drop;
  (void)t_drop;
}

void ExpectRejected(const PointSets& s, const std::string& fragment) {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  try {
    AlignPointSets(ClosedFormOptions(), s.gimbal, s.local, s.weights, &r, &t, nullptr);
    FAIL() << "expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr(fragment));
  }
}

TEST(ClosedForm, RejectsDegenerateInput) {
  std::mt19937 rng(4);
  const PointSets good = MakePoints(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 6, &rng);

  PointSets two = good;
  two.gimbal = good.gimbal.leftCols(2);
  two.local = good.local.leftCols(2);
  two.weights = good.weights.head(2);
  ExpectRejected(two, "at least 3");

  PointSets collinear = good;
  for (int i = 0; i < 6; ++i) {
    collinear.gimbal.col(i) = Eigen::Vector3d(1, 2, 3) * (i + 1.0);
    collinear.local.col(i) = Eigen::Vector3d(3, 2, 1) * (i + 1.0);
  }
  ExpectRejected(collinear, "collinear");

  PointSets coincident = good;
  for (int i = 0; i < 6; ++i) coincident.gimbal.col(i) = Eigen::Vector3d(5, 5, 5);
  ExpectRejected(coincident, "coincident");

  PointSets zero_weight = good;
  zero_weight.weights[2] = 0.0;
  ExpectRejected(zero_weight, "weight of point 3");
  PointSets negative_weight = good;
  negative_weight.weights[1] = -1.0;
  ExpectRejected(negative_weight, "weight of point 2");

  PointSets nan = good;
  nan.local(1, 3) = std::numeric_limits<double>::quiet_NaN();
  ExpectRejected(nan, "not finite");
  PointSets inf = good;
  inf.gimbal(0, 0) = std::numeric_limits<double>::infinity();
  ExpectRejected(inf, "not finite");

  PointSets mismatched = good;
  mismatched.weights = good.weights.head(5);
  ExpectRejected(mismatched, "different sizes");
}

TEST(ClosedForm, DirectionsOnlyGiveTheRotationAndNoTranslation) {
  std::mt19937 rng(8);
  Calibration truth;
  truth.local_from_gimbal = eocal_test::RandomRotation(&rng);
  truth.translation_in_gimbal = Eigen::Vector3d(1, 2, 3);
  eocal_test::SurveySpec spec;
  spec.reference_ranges = false;
  spec.gimbal_ranges = false;
  const ObservationSet set = eocal_test::MakeSurvey(truth, spec, &rng);
  Calibration est;
  ClosedFormSummary summary;
  EstimateClosedForm(ClosedFormOptions(), set, 0.0, &est, &summary);
  EXPECT_FALSE(summary.translation_estimated);
  EXPECT_LT((est.local_from_gimbal - truth.local_from_gimbal).norm(), 1e-12);
  EXPECT_EQ(est.translation_in_gimbal, Eigen::Vector3d::Zero());
}

TEST(ClosedForm, ObservationsWithRangesRecoverTheTruth) {
  std::mt19937 rng(10);
  Calibration truth = Calibration::FromParameters(
      {0.3, -0.2, 12.0}, Eigen::Vector3d(0.4, -0.3, 0.2), 0.05, AzimuthConvention::kNorthClockwise);
  const ObservationSet set = eocal_test::MakeSurvey(truth, eocal_test::SurveySpec(), &rng);
  Calibration est;
  EstimateClosedForm(ClosedFormOptions(), set, truth.pitch_offset_deg, &est, nullptr);
  EXPECT_LT((est.local_from_gimbal - truth.local_from_gimbal).norm(), 1e-12);
  EXPECT_LT((est.translation_in_gimbal - truth.translation_in_gimbal).norm(), 1e-8);
}

// Accumulators of parts merged (each with its own shift, far from the origin) give the closed
// form of the whole: the parallel pass of EstimateClosedForm() relies on it.
TEST(ClosedForm, MergedAccumulatorsEqualOneOverAllPoints) {
  std::mt19937 rng(12);
  const Eigen::Matrix3d r = eocal_test::RandomRotation(&rng);
  const Eigen::Vector3d t(3, -4, 5);
  PointSets s = MakePoints(r, t, 301, &rng);
  s.local.colwise() += Eigen::Vector3d(4e5, -3e5, 2e3);  // a survey far from the origin
  std::uniform_real_distribution<double> w(0.5, 2.0);
  for (Eigen::Index i = 0; i < s.weights.size(); ++i) s.weights[i] = w(rng);
  // Noise so that the fit is not exact and the sums matter.
  std::normal_distribution<double> noise(0.0, 0.01);
  for (Eigen::Index i = 0; i < s.local.size(); ++i) s.local.data()[i] += noise(rng);
  ClosedFormAccumulator whole, first, second, empty;
  whole.AddColumns(s.gimbal, s.local, s.weights);
  first.AddColumns(s.gimbal.leftCols(100), s.local.leftCols(100), s.weights.head(100));
  for (int i = 100; i < 301; ++i) second.Add(s.gimbal.col(i), s.local.col(i), s.weights[i]);
  empty.Merge(first);
  empty.Merge(ClosedFormAccumulator());
  empty.Merge(second);
  EXPECT_EQ(empty.num_points(), 301);
  Eigen::Matrix3d r_whole, r_merged;
  Eigen::Vector3d t_whole, t_merged;
  ClosedFormSummary s_whole, s_merged;
  whole.Solve(ClosedFormOptions(), &r_whole, &t_whole, &s_whole);
  empty.Solve(ClosedFormOptions(), &r_merged, &t_merged, &s_merged);
  EXPECT_LT((r_merged - r_whole).norm(), 1e-13);
  EXPECT_LT((t_merged - t_whole).norm(), 1e-8);
  EXPECT_LT((s_merged.singular_values - s_whole.singular_values).norm(),
            1e-9 * s_whole.singular_values[0]);
  // And the fit itself is right (to the noise).
  EXPECT_LT((r_whole - r).norm(), 1e-4);
}

// The closed form of a set does not depend on the number of threads (beyond rounding).
TEST(ClosedForm, ThreadsGiveTheSameCalibration) {
  std::mt19937 rng(13);
  Calibration truth = Calibration::FromParameters(
      {0.3, -0.2, 12.0}, Eigen::Vector3d(0.4, -0.3, 0.2), 0.0, AzimuthConvention::kNorthClockwise);
  eocal_test::SurveySpec spec;
  spec.n = 120000;
  const ObservationSet set = eocal_test::MakeSurvey(truth, spec, &rng);
  ClosedFormOptions one, two;
  two.num_threads = 2;
  Calibration a, b;
  EstimateClosedForm(one, set, 0.0, &a, nullptr);
  EstimateClosedForm(two, set, 0.0, &b, nullptr);
  EXPECT_LT((a.local_from_gimbal - b.local_from_gimbal).norm(), 1e-13);
  EXPECT_LT((a.translation_in_gimbal - b.translation_in_gimbal).norm(), 1e-10);
  two.num_threads = 0;
  std::string error;
  EXPECT_FALSE(two.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("num_threads"));
}

}  // namespace
}  // namespace eocal
