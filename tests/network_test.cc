// The network adjustment against the truth of simulated sites: every tracker's parameters and
// every unknown target within their stated covariance, over a Monte Carlo of sites.
#include "eocal/network.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "eocal/angles.h"
#include "eocal/geodetic.h"
#include "eocal/network_csv.h"
#include "test_support.h"

namespace eocal {
namespace {

Eigen::Matrix<double, 7, 1> ParameterError(const Calibration& est, const Calibration& truth) {
  Eigen::Matrix<double, 7, 1> e = est.ParameterVector() - truth.ParameterVector();
  for (int k = 0; k < 3; ++k) e[k] = WrapDeg180(e[k]);
  return e;
}

struct MonteCarlo {
  double sum_z2_trackers = 0.0;
  int num_tracker_values = 0;
  int unknown = 0, unknown_within_3_sigma = 0;
  double sum_z2_targets = 0.0;
  int rejected = 0;
};

MonteCarlo RunSites(SiteSimulationOptions sim, int sites) {
  MonteCarlo mc;
  for (int s = 0; s < sites; ++s) {
    sim.seed = 1000 + s;
    const SimulatedSite site = SimulateSite(sim);
    const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
    EXPECT_TRUE(r.converged) << r.termination;
    mc.rejected += !r.global_test.accepted;
    for (size_t k = 0; k < site.truth.size(); ++k) {
      const auto e = ParameterError(r.trackers[k].calibration, site.truth[k]);
      for (int p = 0; p < 7; ++p) {
        mc.sum_z2_trackers += e[p] * e[p] / r.trackers[k].covariance(p, p);
        ++mc.num_tracker_values;
      }
    }
    for (size_t j = 0; j < site.true_targets.size(); ++j) {
      if (site.network.targets[j].known) continue;
      const Eigen::Vector3d e = r.targets[j].position_in_site - site.true_targets[j];
      bool within = true;
      for (int a = 0; a < 3; ++a) {
        const double z = e[a] / std::sqrt(r.targets[j].covariance(a, a));
        within = within && std::abs(z) < 3.0;
        mc.sum_z2_targets += z * z;
      }
      ++mc.unknown;
      mc.unknown_within_3_sigma += within;
    }
  }
  return mc;
}

// A 3-tracker site of 20 known (2 cm) and 40 unknown targets, with laser ranges and without.
TEST(Network, TrackersAndUnknownTargetsWithinTheirCovariance) {
  for (bool ranges : {true, false}) {
    SiteSimulationOptions sim;
    sim.ranges = ranges;
    const MonteCarlo mc = RunSites(sim, 40);
    const double z_trackers = std::sqrt(mc.sum_z2_trackers / mc.num_tracker_values);
    const double z_targets = std::sqrt(mc.sum_z2_targets / (3.0 * mc.unknown));
    EXPECT_NEAR(z_trackers, 1.0, 0.12) << "ranges " << ranges;
    EXPECT_NEAR(z_targets, 1.0, 0.08) << "ranges " << ranges;
    EXPECT_GE(mc.unknown_within_3_sigma, 0.98 * mc.unknown) << "ranges " << ranges;
    EXPECT_LE(mc.rejected, 6) << "ranges " << ranges;
  }
}

TEST(Network, UndeterminedBlocksAreNamed) {
  SiteSimulationOptions sim;
  sim.ranges = false;
  SimulatedSite site = SimulateSite(sim);
  // U60 seen by T1 only, without a range; T3 sees no known target.
  std::vector<NetworkObservation> kept;
  for (const NetworkObservation& o : site.network.observations) {
    const bool last = o.target == sim.num_targets - 1;
    const bool t3_known = o.tracker == 2 && site.network.targets[o.target].known;
    if ((last && o.tracker != 0) || t3_known) continue;
    kept.push_back(o);
  }
  site.network.observations = kept;
  try {
    AdjustNetwork(site.network, NetworkOptions());
    FAIL() << "not determined";
  } catch (const Error& e) {
    EXPECT_NE(e.message().find("target 'U60': unknown and seen by one tracker without a range"),
              std::string::npos)
        << e.message();
    EXPECT_NE(e.message().find("tracker 'T3': 0 observation(s) of known targets"),
              std::string::npos)
        << e.message();
  }
}

// A mis-surveyed known target is named by its prior's w-test.
TEST(Network, AMisSurveyedTargetFailsItsPriorsWTest) {
  SiteSimulationOptions sim;
  SimulatedSite site = SimulateSite(sim);
  site.network.targets[4].surveyed_in_site += Eigen::Vector3d(0.3, 0.0, 0.0);
  const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
  int worst = 0;
  for (size_t j = 0; j < r.targets.size(); ++j)
    if (std::abs(r.targets[j].w) > std::abs(r.targets[worst].w) || std::isnan(r.targets[worst].w))
      if (!std::isnan(r.targets[j].w)) worst = static_cast<int>(j);
  EXPECT_EQ(worst, 4);
  EXPECT_GT(std::abs(r.targets[4].w), 5.0);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// A reading of a site point by a tracker (conventions.md, written out here): (az, el - d) of
// p = R^T (x - nominal) - T, north_cw, with noise on the sky.
NetworkReading ReadingOf(const Calibration& truth, const NetworkTracker& tracker, int k,
                         const Eigen::Vector3d& x, bool range, std::mt19937_64* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d p = truth.local_from_gimbal.transpose() * (x - tracker.nominal_in_site) -
                            truth.translation_in_gimbal;
  const double el = std::atan2(p.z(), std::hypot(p.x(), p.y())) * kDegPerRad;
  const double s = tracker.sigma_arcsec / 3600.0;
  NetworkReading r;
  r.tracker = k;
  r.gimbal_az_deg =
      std::atan2(p.x(), p.y()) * kDegPerRad + s / std::cos(el * kRadPerDeg) * normal(*rng);
  r.gimbal_el_deg = el - truth.pitch_offset_deg + s * normal(*rng);
  if (range) r.gimbal_range = p.norm() + tracker.sigma_range * normal(*rng);
  return r;
}

// New targets seen by two trackers (angles only) or one with a range: within the covariance the
// intersection states (readings and calibrations), over sites and points.
TEST(Network, IntersectionIsWithinItsStatedCovariance) {
  for (int mode = 0; mode < 2; ++mode) {  // 0: two trackers, angles only; 1: one with a range
    double sum_z2 = 0.0;
    int n = 0, within = 0;
    for (int s = 0; s < 30; ++s) {
      SiteSimulationOptions sim;
      sim.seed = 500 + s;
      sim.ranges = mode == 1;
      const SimulatedSite site = SimulateSite(sim);
      const NetworkResult result = AdjustNetwork(site.network, NetworkOptions());
      const NetworkCalibration cal = NetworkCalibrationOf(site.network, result);
      std::mt19937_64 rng(77 + s);
      std::uniform_real_distribution<double> unit(0.0, 1.0);
      for (int p = 0; p < 20; ++p) {
        const double az = 360 * unit(rng), el = 15 * unit(rng), range = 200 + 1000 * unit(rng);
        const Eigen::Vector3d x =
            range * UnitVectorFromAzEl(az, el, AzimuthConvention::kNorthClockwise);
        std::vector<NetworkReading> readings;
        readings.push_back(ReadingOf(site.truth[0], cal.trackers[0], 0, x, mode == 1, &rng));
        if (mode == 0)
          readings.push_back(ReadingOf(site.truth[1], cal.trackers[1], 1, x, false, &rng));
        const Intersection i = IntersectReadings(cal, readings);
        bool ok = true;
        for (int a = 0; a < 3; ++a) {
          const double z = (i.position_in_site[a] - x[a]) / std::sqrt(i.covariance(a, a));
          sum_z2 += z * z;
          ok = ok && std::abs(z) < 3.0;
        }
        n += 1;
        within += ok;
      }
    }
    EXPECT_NEAR(std::sqrt(sum_z2 / (3.0 * n)), 1.0, 0.1) << "mode " << mode;
    EXPECT_GE(within, 0.97 * n) << "mode " << mode;
  }
}

TEST(Network, OneTrackerWithoutARangeIsNoIntersection) {
  const SimulatedSite site = SimulateSite(SiteSimulationOptions());
  const NetworkCalibration cal =
      NetworkCalibrationOf(site.network, AdjustNetwork(site.network, NetworkOptions()));
  NetworkReading r;
  r.gimbal_az_deg = 10, r.gimbal_el_deg = 5;
  EXPECT_THROW(IntersectReadings(cal, {r, r}), Error);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// eocal's solver and the straightforward Ceres formulation find the same minimum, with and
// without a robust loss (eocal's stops when its steps are below 1e-3 sigma: the two agree to
// 1e-2 sigma).
TEST(Network, OwnSolverAndCeresAgree) {
  for (LossType loss : {LossType::kNone, LossType::kCauchy}) {
    SiteSimulationOptions sim;
    sim.seed = 99;
    sim.ranges = loss == LossType::kNone;
    const SimulatedSite site = SimulateSite(sim);
    NetworkOptions a, b;
    a.loss = b.loss = loss;
    b.solver = NetworkOptions::Solver::kCeres;
    const NetworkResult ra = AdjustNetwork(site.network, a), rb = AdjustNetwork(site.network, b);
    ASSERT_TRUE(ra.converged) << ra.termination;
    ASSERT_TRUE(rb.converged) << rb.termination;
    EXPECT_NEAR(ra.final_cost, rb.final_cost, 1e-6 * rb.final_cost);
    for (size_t k = 0; k < ra.trackers.size(); ++k) {
      const auto da = ra.trackers[k].calibration.ParameterVector();
      const auto db = rb.trackers[k].calibration.ParameterVector();
      for (int p = 0; p < 7; ++p)
        EXPECT_NEAR(da[p], db[p], 1e-2 * std::sqrt(ra.trackers[k].covariance(p, p))) << k << p;
    }
    for (size_t j = 0; j < ra.targets.size(); ++j)
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(ra.targets[j].position_in_site[a], rb.targets[j].position_in_site[a],
                    1e-2 * std::sqrt(ra.targets[j].covariance(a, a)))
            << j;
  }
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// The same site given in WGS84 (--site): the targets come out where the flat site frame puts
// them, and each tracker's rotation is that of its own East-North-Up frame (R' = M R).
TEST(Network, WgsPositionsGiveEachTrackerItsOwnEastNorthUp) {
  SiteSimulationOptions sim;
  sim.tracker_radius = 1500.0;  // far enough for the frames to differ by arcseconds
  const SimulatedSite site = SimulateSite(sim);
  const std::string dir = eocal_test::TempDir();
  const GeodeticPosition origin{35.0, -106.5, 1600.0};
  const LocalGeodeticFrame frame(origin);
  char buf[256];
  std::string trackers = "tracker,lat_deg,lon_deg,h_m\n",
              targets = "id,lat_deg,lon_deg,h_m,sigma_m\n";
  for (const NetworkTracker& t : site.network.trackers) {
    const GeodeticPosition g = frame.GeodeticFromLocal(t.nominal_in_site);
    std::snprintf(buf, sizeof(buf), "%s,%.12f,%.12f,%.6f\n", t.name.c_str(), g.lat_deg, g.lon_deg,
                  g.h_m);
    trackers += buf;
  }
  for (const NetworkTarget& t : site.network.targets) {
    if (!t.known) {
      targets += t.id + ",,,,\n";
      continue;
    }
    const GeodeticPosition g = frame.GeodeticFromLocal(t.surveyed_in_site);
    std::snprintf(buf, sizeof(buf), "%s,%.12f,%.12f,%.6f,%g\n", t.id.c_str(), g.lat_deg, g.lon_deg,
                  g.h_m, t.sigma);
    targets += buf;
  }
  eocal_test::WriteText(dir + "/trackers.csv", trackers);
  eocal_test::WriteText(dir + "/targets.csv", targets);
  eocal_test::WriteText(dir + "/obs.csv", FormatNetworkObservationsCsv(site.network));
  const Network wgs =
      ReadNetwork(dir + "/obs.csv", dir + "/targets.csv", dir + "/trackers.csv", origin);
  // Each tracker's frame turns by the angle between its vertical and the origin's: ~1500 m / R.
  const double turn = Eigen::AngleAxisd(wgs.trackers[0].local_from_site).angle();
  EXPECT_NEAR(turn, 1500.0 / 6.371e6, 2e-5);
  // The flat site's readings in the earth's frames: R' = M R absorbs the turn exactly.
  const NetworkResult flat = AdjustNetwork(site.network, NetworkOptions());
  const NetworkResult round = AdjustNetwork(wgs, NetworkOptions());
  EXPECT_NEAR(round.final_cost, flat.final_cost,
              1e-5 * flat.final_cost);  // both stop at 1e-2 sigma
  for (size_t j = 0; j < flat.targets.size(); ++j)
    EXPECT_LT((round.targets[j].position_in_site - flat.targets[j].position_in_site).norm(), 2e-5);
  for (size_t k = 0; k < flat.trackers.size(); ++k) {
    const Eigen::Matrix3d expected =
        wgs.trackers[k].local_from_site * flat.trackers[k].calibration.local_from_gimbal;
    EXPECT_LT((round.trackers[k].calibration.local_from_gimbal - expected).norm(), 1e-7) << k;
  }
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// A simulated site of 30 targets (3 trackers, a third of the targets known).
SimulatedSite SiteOf30Targets(std::uint64_t seed) {
  SiteSimulationOptions sim;
  sim.num_targets = 30;
  sim.seed = seed;
  return SimulateSite(sim);
}

// The network's three files as FormatNetwork*Csv() write them, read back by ReadNetwork().
Network WrittenAndReadBack(const Network& network) {
  const std::string dir = eocal_test::TempDir();
  eocal_test::WriteText(dir + "/obs.csv", FormatNetworkObservationsCsv(network));
  eocal_test::WriteText(dir + "/targets.csv", FormatNetworkTargetsCsv(network));
  eocal_test::WriteText(dir + "/trackers.csv", FormatNetworkTrackersCsv(network));
  return ReadNetwork(dir + "/obs.csv", dir + "/targets.csv", dir + "/trackers.csv");
}

// Separate horizontal and vertical survey sigmas: written by the targets' CSV as sigma_h_m and
// sigma_v_m and read back, and a larger vertical sigma leaves the known targets' heights freer
// (NetworkOutliers.RedundancyNumbersAndWTestsAreThoseOfTheDenseProblem checks the weights).
TEST(Network, HorizontalAndVerticalTargetSigmasRoundTripAndWeigh) {
  SimulatedSite site = SiteOf30Targets(21);
  const NetworkResult isotropic = AdjustNetwork(site.network, NetworkOptions());
  for (NetworkTarget& t : site.network.targets)
    if (t.known) t.sigma_vertical = 10.0 * t.sigma;
  const Network read = WrittenAndReadBack(site.network);
  ASSERT_EQ(read.targets.size(), site.network.targets.size());
  for (size_t j = 0; j < read.targets.size(); ++j) {
    EXPECT_DOUBLE_EQ(read.targets[j].sigma, site.network.targets[j].sigma) << j;
    EXPECT_DOUBLE_EQ(read.targets[j].sigma_vertical, site.network.targets[j].sigma_vertical) << j;
  }
  const NetworkResult split = AdjustNetwork(read, NetworkOptions());
  ASSERT_TRUE(split.converged) << split.termination;
  int freer = 0, known = 0;
  for (size_t j = 0; j < read.targets.size(); ++j) {
    if (!read.targets[j].known) continue;
    ++known;
    freer += split.targets[j].covariance(2, 2) > 1.5 * isotropic.targets[j].covariance(2, 2);
  }
  EXPECT_EQ(freer, known);
}

// Face 2 readings (plunged: az + 180, 180 - el - 2d for the same direction) of every other
// target: the site adjusts within its covariance of the truth, the pitch offset better
// determined than with face 1 alone, and the CSV keeps the face column.
TEST(Network, FaceTwoReadingsAdjustWithTheirOwnElevations) {
  SimulatedSite site = SiteOf30Targets(31);
  const NetworkResult face1 = AdjustNetwork(site.network, NetworkOptions());
  for (NetworkObservation& o : site.network.observations) {
    if (o.target % 2 == 0) continue;
    o.face = 2;
    o.gimbal_az_deg = WrapDeg360(o.gimbal_az_deg + 180.0);
    o.gimbal_el_deg = 180.0 - o.gimbal_el_deg - 2.0 * site.truth[o.tracker].pitch_offset_deg;
  }
  const Network read = WrittenAndReadBack(site.network);
  for (size_t i = 0; i < read.observations.size(); ++i)
    ASSERT_EQ(read.observations[i].face, site.network.observations[i].face) << i;
  const NetworkResult both = AdjustNetwork(read, NetworkOptions());
  ASSERT_TRUE(both.converged) << both.termination;
  EXPECT_TRUE(both.global_test.accepted);
  for (size_t k = 0; k < site.truth.size(); ++k) {
    const auto e = ParameterError(both.trackers[k].calibration, site.truth[k]);
    for (int p = 0; p < 7; ++p)
      EXPECT_LT(std::abs(e[p]), 4.0 * std::sqrt(both.trackers[k].covariance(p, p))) << k << p;
    EXPECT_LT(both.trackers[k].covariance(6, 6), face1.trackers[k].covariance(6, 6)) << k;
  }
}

}  // namespace
}  // namespace eocal
