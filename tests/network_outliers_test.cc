// The network's one outlier verdict and its readings' w-tests (network_outliers.h): the
// redundancy numbers against a dense least-squares problem built here from the model's
// definition, blunders found and refitted without, what the network cannot do without kept.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "eocal/angles.h"
#include "eocal/network.h"

namespace eocal {
namespace {

// The whitened residuals of a reading by the model's definition (conventions.md): the target in
// the gimbal frame, p = R^T (X - nominal) - T, against the ray u(a, e + d): its azimuth on the
// sky and elevation over the sigma, and with a range |p| - rho over its sigma.
std::vector<double> WhitenedReading(const NetworkTracker& tracker, const NetworkObservation& o,
                                    const Eigen::Matrix<double, 7, 1>& theta,
                                    const Eigen::Vector3d& x) {
  const Calibration c = Calibration::FromParameters(
      {theta[0], theta[1], theta[2]}, theta.segment<3>(3), theta[6], tracker.convention);
  const Eigen::Vector3d p =
      c.local_from_gimbal.transpose() * (tracker.local_from_site * (x - tracker.nominal_in_site)) -
      c.translation_in_gimbal;
  const AzEl seen = AzElFromVector(p, tracker.convention);
  const double el = o.gimbal_el_deg + c.pitch_offset_deg;
  std::vector<double> r = {WrapDeg180(seen.az_deg - o.gimbal_az_deg) * std::cos(DegToRad(el)) *
                               3600.0 / tracker.sigma_arcsec,
                           (seen.el_deg - el) * 3600.0 / tracker.sigma_arcsec};
  if (std::isfinite(o.gimbal_range)) r.push_back((p.norm() - o.gimbal_range) / tracker.sigma_range);
  return r;
}

// The dense whitened design matrix at the result (trackers' 7 parameters, then each free
// target's 3) by central differences, its rows those of the readings in the fit and the priors;
// the redundancy number of each row, 1 - a_i^T N^-1 a_i; per reading the smallest of its rows'.
struct Dense {
  std::vector<double> reading_redundancy;  // per observation (NaN out of the fit)
  std::vector<double> reading_w;           // e / sqrt(r) of largest |.| of its rows
  // delta0 / sqrt(r) in the rows' units: of the angles the larger (arcsec), of the range (m);
  // and the largest bias-to-noise ratio delta0 sqrt((1 - r) / r).
  std::vector<double> mdb_arcsec, mdb_range, bnr;
  double sum_redundancy = 0.0;
  Eigen::MatrixXd n_inv;    // the a priori covariance of every parameter
  std::vector<int> column;  // of each target's block (-1: held)
};

Dense DenseRedundancy(const Network& network, const NetworkResult& result) {
  const double delta0 = result.w_test.delta0;
  const int nt = static_cast<int>(network.trackers.size());
  std::vector<int> column(network.targets.size(), -1);
  int u = 7 * nt;
  for (size_t j = 0; j < network.targets.size(); ++j)
    if (!network.targets[j].known || network.targets[j].sigma > 0.0) column[j] = u, u += 3;
  std::vector<Eigen::Matrix<double, 7, 1>> theta;
  for (const NetworkTrackerResult& t : result.trackers)
    theta.push_back(t.calibration.ParameterVector());
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> residual;
  std::vector<int> row_reading;
  std::vector<double> row_sigma;  // the row's unit: arcsec or m (a reading's sigma)
  std::vector<int> row_component;
  const double h = 1e-6;
  for (size_t i = 0; i < network.observations.size(); ++i) {
    const NetworkObservation& o = network.observations[i];
    if (!result.readings[i].in_fit) continue;
    const NetworkTracker& tracker = network.trackers[o.tracker];
    const Eigen::Vector3d x = result.targets[o.target].position_in_site;
    const int m = std::isfinite(o.gimbal_range) ? 3 : 2;
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(m, u);
    for (int p = 0; p < 7; ++p) {
      Eigen::Matrix<double, 7, 1> plus = theta[o.tracker], minus = theta[o.tracker];
      plus[p] += h, minus[p] -= h;
      const auto rp = WhitenedReading(tracker, o, plus, x);
      const auto rm = WhitenedReading(tracker, o, minus, x);
      for (int c = 0; c < m; ++c) a(c, 7 * o.tracker + p) = (rp[c] - rm[c]) / (2 * h);
    }
    if (column[o.target] >= 0) {
      for (int p = 0; p < 3; ++p) {
        Eigen::Vector3d plus = x, minus = x;
        plus[p] += 1e-4, minus[p] -= 1e-4;
        const auto rp = WhitenedReading(tracker, o, theta[o.tracker], plus);
        const auto rm = WhitenedReading(tracker, o, theta[o.tracker], minus);
        for (int c = 0; c < m; ++c) a(c, column[o.target] + p) = (rp[c] - rm[c]) / 2e-4;
      }
    }
    const auto e = WhitenedReading(tracker, o, theta[o.tracker], x);
    for (int c = 0; c < m; ++c) {
      rows.push_back(a.row(c).transpose()), row_reading.push_back(i);
      residual.push_back(e[c]);
      row_sigma.push_back(c < 2 ? tracker.sigma_arcsec : tracker.sigma_range);
      row_component.push_back(c);
    }
  }
  for (size_t j = 0; j < network.targets.size(); ++j) {
    if (!network.targets[j].known || column[j] < 0) continue;
    for (int p = 0; p < 3; ++p) {
      Eigen::VectorXd a = Eigen::VectorXd::Zero(u);
      a[column[j] + p] = 1.0 / network.targets[j].SigmaInSite()[p];
      rows.push_back(a), row_reading.push_back(-1), residual.push_back(0.0);
      row_sigma.push_back(0.0), row_component.push_back(-1);
    }
  }
  Eigen::MatrixXd design(rows.size(), u);
  for (size_t r = 0; r < rows.size(); ++r) design.row(r) = rows[r].transpose();
  Dense out;
  out.n_inv = (design.transpose() * design).inverse();
  out.column = column;
  const Eigen::MatrixXd& n_inv = out.n_inv;
  out.reading_redundancy.assign(network.observations.size(), NAN);
  out.reading_w.assign(network.observations.size(), 0.0);
  out.mdb_arcsec.assign(network.observations.size(), 0.0);
  out.mdb_range.assign(network.observations.size(), NAN);
  out.bnr.assign(network.observations.size(), 0.0);
  for (size_t r = 0; r < rows.size(); ++r) {
    const double red = 1.0 - rows[r].dot(n_inv * rows[r]);
    out.sum_redundancy += red;
    if (row_reading[r] < 0) continue;
    double& smallest = out.reading_redundancy[row_reading[r]];
    smallest = std::isnan(smallest) ? red : std::min(smallest, red);
    double& w = out.reading_w[row_reading[r]];
    const double wr = residual[r] / std::sqrt(red);
    if (std::abs(wr) > std::abs(w)) w = wr;
    const int i = row_reading[r];
    const double mdb = delta0 / std::sqrt(red) * row_sigma[r];
    if (row_component[r] == 2)
      out.mdb_range[i] = mdb;
    else
      out.mdb_arcsec[i] = std::max(out.mdb_arcsec[i], mdb);
    out.bnr[i] = std::max(out.bnr[i], delta0 * std::sqrt((1.0 - red) / red));
  }
  return out;
}

NetworkResult AdjustRobustly(const Network& network) {
  NetworkOptions robust;
  robust.loss = LossType::kCauchy;
  return AdjustNetwork(network, robust);
}

SimulatedSite SmallSite(bool ranges, std::uint64_t seed) {
  SiteSimulationOptions sim;
  sim.num_targets = 18;
  sim.known_fraction = 0.5;
  sim.ranges = ranges;
  sim.seed = seed;
  return SimulateSite(sim);
}

// The readings' redundancy numbers and w-tests, and the targets' covariance, are those of the
// dense problem: its design by differences of the model's definition, N = A^T A inverted as a
// whole; with isotropic survey sigmas and with horizontal 1 cm, vertical 5 cm.
TEST(NetworkOutliers, RedundancyNumbersAndWTestsAreThoseOfTheDenseProblem) {
  for (int variant = 0; variant < 3; ++variant) {
    SimulatedSite site = SmallSite(variant != 1, 5);
    if (variant == 2)
      for (NetworkTarget& t : site.network.targets)
        if (t.known) t.sigma = 0.01, t.sigma_vertical = 0.05;
    const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
    ASSERT_TRUE(r.converged) << r.termination;
    ASSERT_TRUE(r.tests_computed);
    const Dense dense = DenseRedundancy(site.network, r);
    EXPECT_NEAR(dense.sum_redundancy, r.redundancy, 1e-4 * r.redundancy);
    for (size_t j = 0; j < site.network.targets.size(); ++j) {
      if (dense.column[j] < 0) continue;
      const Eigen::Matrix3d c =
          r.variance_factor * dense.n_inv.block<3, 3>(dense.column[j], dense.column[j]);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(r.targets[j].covariance(a, a), c(a, a), 1e-4 * c(a, a)) << j << a;
      if (site.network.targets[j].known) {
        EXPECT_TRUE(std::isfinite(r.targets[j].w)) << j;
      }
    }
    for (size_t i = 0; i < r.readings.size(); ++i) {
      EXPECT_NEAR(r.readings[i].redundancy, dense.reading_redundancy[i], 1e-4) << i;
      EXPECT_NEAR(r.readings[i].w, dense.reading_w[i], 1e-3 * (1.0 + std::abs(r.readings[i].w)))
          << i;
      // Their reliability, calibrate's (reliability.cc): MDB and bias-to-noise ratio.
      EXPECT_NEAR(r.readings[i].mdb_arcsec, dense.mdb_arcsec[i], 1e-3 * dense.mdb_arcsec[i]) << i;
      EXPECT_NEAR(r.readings[i].bnr, dense.bnr[i], 1e-3 * dense.bnr[i]) << i;
      if (std::isnan(dense.mdb_range[i])) {
        EXPECT_TRUE(std::isnan(r.readings[i].mdb_range)) << i;
      } else {
        EXPECT_NEAR(r.readings[i].mdb_range, dense.mdb_range[i], 1e-3 * dense.mdb_range[i]) << i;
      }
    }
  }
}

// The family-wise number of tests: every component of the readings in the fit and every seen
// survey prior; a known target with a sigma that no reading sees has a prior of redundancy 0,
// which is not a test.
TEST(NetworkOutliers, AnUnseenTargetsPriorIsNotCountedAsATest) {
  SimulatedSite site = SmallSite(true, 5);
  const NetworkResult before = AdjustNetwork(site.network, NetworkOptions());
  NetworkTarget unseen;
  unseen.id = "UNSEEN";
  unseen.known = true;
  unseen.surveyed_in_site = Eigen::Vector3d(100, 200, 5);
  unseen.sigma = 0.02;
  site.network.targets.push_back(unseen);
  const NetworkResult after = AdjustNetwork(site.network, NetworkOptions());
  EXPECT_EQ(after.w_test.num_tests, before.w_test.num_tests);
  EXPECT_EQ(after.redundancy, before.redundancy);
  int components = 0, priors = 0;
  for (const NetworkObservation& o : site.network.observations)
    components += std::isfinite(o.gimbal_range) ? 3 : 2;
  for (const NetworkTarget& t : site.network.targets) priors += t.known && t.sigma > 0.0;
  EXPECT_EQ(after.w_test.num_tests, components + 3 * (priors - 1));
}

// Without blunders, at the family-wise alpha 0.001 a site has a flagged reading once in 1000:
// none in 40 sites (2 allowed), and the w-tests of every reading are computed.
TEST(NetworkOutliers, CleanSitesHaveNoOutliers) {
  int flagged = 0;
  for (int s = 0; s < 40; ++s) {
    const SimulatedSite site = SmallSite(s % 2 == 0, 40 + s);
    const NetworkResult r = AdjustRobustly(site.network);
    ASSERT_TRUE(r.converged) << r.termination;
    for (const NetworkReadingResidual& reading : r.readings) {
      if (!reading.in_fit) continue;
      EXPECT_TRUE(std::isfinite(reading.w));
      EXPECT_LT(std::abs(reading.w), r.w_test.critical_value + 2.0);
    }
    flagged += r.num_outliers;
    EXPECT_EQ(r.num_mis_surveyed, 0);
  }
  EXPECT_LE(flagged, 2);
}

// A blunder on a reading of an unknown target three trackers see and one on a known target's:
// the robust fit flags both, the refit leaves them out, and its solution is the least-squares
// fit of the network with them masked.
TEST(NetworkOutliers, BlundersAreLeftOutAndTheRestRefitted) {
  SimulatedSite site = SmallSite(true, 7);
  std::vector<int> blundered;
  for (size_t i = 0; i < site.network.observations.size() && blundered.size() < 2; ++i) {
    const NetworkObservation& o = site.network.observations[i];
    const bool known = site.network.targets[o.target].known;
    if (known == blundered.empty()) continue;  // first an unknown target's, then a known one's
    site.network.observations[i].gimbal_az_deg += 0.05;
    blundered.push_back(static_cast<int>(i));
  }
  ASSERT_EQ(blundered.size(), 2u);
  const NetworkResult r = AdjustRobustly(site.network);
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_EQ(r.num_outliers, 2);
  EXPECT_EQ(r.num_outliers_kept, 0);
  for (int i : blundered) {
    EXPECT_TRUE(r.readings[i].outlier) << i;
    EXPECT_FALSE(r.readings[i].in_fit) << i;
    EXPECT_TRUE(std::isnan(r.readings[i].w)) << i;
  }
  Network masked = site.network;
  for (int i : blundered) masked.observations[i].weight = 0.0;
  const NetworkResult m = AdjustNetwork(masked, NetworkOptions());
  EXPECT_NEAR(r.variance_factor, m.variance_factor, 1e-6);
  EXPECT_EQ(r.redundancy, m.redundancy);
  for (size_t k = 0; k < r.trackers.size(); ++k) {
    const auto a = r.trackers[k].calibration.ParameterVector();
    const auto b = m.trackers[k].calibration.ParameterVector();
    for (int p = 0; p < 7; ++p)
      EXPECT_NEAR(a[p], b[p], 1e-2 * std::sqrt(m.trackers[k].covariance(p, p))) << k << p;
    EXPECT_NEAR(r.trackers[k].covariance(0, 0), m.trackers[k].covariance(0, 0),
                1e-3 * m.trackers[k].covariance(0, 0));
  }
  // Under the loss 'none' the blunders stay in the fit, flagged and kept, with a warning.
  const NetworkResult plain = AdjustNetwork(site.network, NetworkOptions());
  EXPECT_GE(plain.num_outliers_kept, 1);
  EXPECT_EQ(plain.num_outliers, plain.num_outliers_kept);
  EXPECT_FALSE(plain.warnings.empty());
}

// An unknown target two trackers see without ranges has no reading to spare: a blunder on one
// is flagged but kept (left out, the target would not be determined).
TEST(NetworkOutliers, AReadingTheNetworkCannotDoWithoutIsKept) {
  SimulatedSite site = SmallSite(false, 9);
  Network& network = site.network;
  int target = -1;
  for (size_t j = 0; j < network.targets.size() && target < 0; ++j)
    if (!network.targets[j].known) target = static_cast<int>(j);
  ASSERT_GE(target, 0);
  int blundered = -1, seen = 0;
  for (size_t i = 0; i < network.observations.size(); ++i) {
    NetworkObservation& o = network.observations[i];
    if (o.target != target) continue;
    if (++seen > 2) o.weight = 0.0;  // two trackers only
    if (seen == 1) o.gimbal_el_deg += 0.2, blundered = static_cast<int>(i);
  }
  const NetworkResult r = AdjustRobustly(network);
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_TRUE(r.readings[blundered].outlier);
  EXPECT_TRUE(r.readings[blundered].in_fit);
  EXPECT_GE(r.num_outliers_kept, 1);
  bool warned = false;
  for (const std::string& w : r.warnings) warned = warned || w.find("cannot do without") != w.npos;
  EXPECT_TRUE(warned);
}

// A known target surveyed 30 cm off (15 of its sigmas, its readings with ranges at 1 cm): the
// robust fit flags its survey, not its readings; the refit adjusts it from its readings alone,
// as the least-squares fit of the network with the target declared unknown.
TEST(NetworkOutliers, AMisSurveyedTargetIsNamedAndAdjustedWithoutItsSurvey) {
  SimulatedSite site = SmallSite(true, 11);
  int target = -1;
  for (size_t j = 0; j < site.network.targets.size() && target < 0; ++j)
    if (site.network.targets[j].known) target = static_cast<int>(j);
  site.network.targets[target].surveyed_in_site.x() += 0.3;
  const NetworkResult r = AdjustRobustly(site.network);
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_EQ(r.num_outliers, 0);
  EXPECT_EQ(r.num_mis_surveyed, 1);
  EXPECT_TRUE(r.targets[target].mis_surveyed);
  EXPECT_FALSE(r.targets[target].prior_in_fit);
  EXPECT_TRUE(std::isnan(r.targets[target].w));
  EXPECT_NEAR(r.targets[target].shift.x(), -0.3, 0.05);
  Network unknown = site.network;
  unknown.targets[target].known = false;
  unknown.targets[target].sigma = 0.0;
  const NetworkResult u = AdjustNetwork(unknown, NetworkOptions());
  EXPECT_EQ(r.redundancy, u.redundancy);
  EXPECT_NEAR(r.variance_factor, u.variance_factor, 1e-6);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(r.targets[target].position_in_site[a], u.targets[target].position_in_site[a],
                1e-2 * std::sqrt(u.targets[target].covariance(a, a)));
}

// Sites with 3% of their readings given gross errors of 18-72 arcsec (9-36 sigma) in both
// angles: the verdict finds at least 90% of them and flags at most one clean reading in all.
TEST(NetworkOutliers, FindsSimulatedBlundersWithoutFalseAlarms) {
  int blunders = 0, found = 0, false_alarms = 0;
  for (int s = 0; s < 10; ++s) {
    SiteSimulationOptions sim;
    sim.num_targets = 60;
    sim.angle_noise_arcsec = 2.0;
    sim.outlier_fraction = 0.03;
    sim.outlier_size_deg = 0.02;
    sim.ranges = s % 2 == 0;
    sim.seed = 70 + s;
    const SimulatedSite site = SimulateSite(sim);
    const NetworkResult r = AdjustRobustly(site.network);
    ASSERT_TRUE(r.converged) << r.termination;
    for (size_t i = 0; i < r.readings.size(); ++i) {
      blunders += site.is_outlier[i];
      found += site.is_outlier[i] && r.readings[i].outlier;
      false_alarms += !site.is_outlier[i] && r.readings[i].outlier;
    }
  }
  ASSERT_GT(blunders, 30);
  EXPECT_GE(found, 0.9 * blunders) << found << " of " << blunders;
  EXPECT_LE(false_alarms, 1);
}

}  // namespace
}  // namespace eocal
