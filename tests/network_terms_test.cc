// The trackers' axis and range terms in a network (network.h, NetworkTracker::terms): against
// calibrate's fit with terms on the same readings (one tracker, exact targets: one model, two
// solvers), against the truth of simulated sites, against a dense least-squares problem built
// here from the model's functions (calibration.h), and what the network cannot determine.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include "eocal/angles.h"
#include "eocal/calibrate.h"
#include "eocal/error.h"
#include "eocal/network.h"
#include "eocal/network_csv.h"
#include "eocal/network_report.h"

namespace eocal {
namespace {

// Every tracker with collimation, non-perpendicularity, tube flexure and a range constant.
SiteSimulationOptions SiteWithTerms(int trackers, std::uint64_t seed) {
  SiteSimulationOptions sim;
  sim.num_trackers = trackers;
  sim.num_targets = 60;
  sim.min_el_deg = -2.0;
  sim.max_el_deg = 50.0;
  sim.terms = {{kTermCA, 25.0}, {kTermNPAE, -18.0}, {kTermTF, 12.0}, {kTermRC, 0.03}};
  sim.seed = seed;
  return sim;
}

// The tracker's value of each of its parameters: the 7 (angles wrapped against `truth`), then
// its terms in Term order.
Eigen::VectorXd Values(const NetworkTracker& tracker, const Calibration& c,
                       const Calibration& truth) {
  Eigen::VectorXd v(NumTrackerParameters(tracker));
  v.head<7>() = c.ParameterVector();
  for (int k = 0; k < 3; ++k)
    v[k] = truth.ParameterVector()[k] + WrapDeg180(v[k] - truth.ParameterVector()[k]);
  int a = 7;
  for (int t : TrackerTermIds(tracker)) v[a++] = c.TermValue(t);
  return v;
}

TEST(NetworkTerms, OneTrackerWithExactTargetsGivesCalibratesFitWithTerms) {
  SiteSimulationOptions sim = SiteWithTerms(1, 3);
  sim.known_fraction = 1.0;
  sim.target_sigma = 0.0;
  const SimulatedSite site = SimulateSite(sim);
  const NetworkResult network = AdjustNetwork(site.network, NetworkOptions());
  ObservationSet set;
  for (const NetworkObservation& o : site.network.observations) {
    Observation reading;
    reading.gimbal_az_deg = o.gimbal_az_deg;
    reading.gimbal_el_deg = o.gimbal_el_deg;
    reading.gimbal_range = o.gimbal_range;
    reading.target_in_local = site.network.targets[o.target].surveyed_in_site;
    set.Add(reading, site.network.targets[o.target].id);
  }
  CalibrateOptions options;
  options.refine.loss = LossType::kNone;
  options.refine.sigma_arcsec = 2.0;
  options.refine.sigma_range = 0.005;
  options.refine.terms = site.network.trackers[0].terms;
  CalibrationRecord record;
  CalibrateSummary summary;
  Calibrate(options, set, &record, &summary);
  ASSERT_TRUE(record.usable);
  ASSERT_TRUE(record.full_covariance.has_value());
  const NetworkTracker& tracker = site.network.trackers[0];
  const Eigen::VectorXd ours = Values(tracker, network.trackers[0].calibration, site.truth[0]);
  const Eigen::VectorXd theirs = Values(tracker, record.calibration, site.truth[0]);
  const Eigen::MatrixXd& c = network.trackers[0].covariance_with_terms;
  ASSERT_EQ(c.rows(), 11);
  ASSERT_EQ(record.full_covariance->rows(), 11);
  for (int p = 0; p < 11; ++p) {
    const double sigma = std::sqrt((*record.full_covariance)(p, p));
    EXPECT_LT(std::abs(ours[p] - theirs[p]), 1e-4 * sigma) << p;
    EXPECT_NEAR(std::sqrt(c(p, p)), sigma, 1e-3 * sigma) << p;
  }
  EXPECT_EQ(network.redundancy, record.refinement->summary.redundancy);
  ASSERT_EQ(network.trackers[0].terms.size(), 4u);
  EXPECT_EQ(network.trackers[0].terms[0].term, kTermCA);
  EXPECT_EQ(network.trackers[0].terms[3].term, kTermRC);
}

// Both faces: a plunged reading of a target turns CA's sign and not NPAE's, so face pairs tell
// them apart. Each target is read on both faces (from the truth, with the noise of the site);
// the network and calibrate agree on the fit, and CA and NPAE are better determined than with
// one face.
TEST(NetworkTerms, BothFacesGiveCalibratesFitAndSeparateCAFromNPAE) {
  SiteSimulationOptions sim = SiteWithTerms(1, 13);
  sim.known_fraction = 1.0;
  sim.target_sigma = 0.0;
  sim.num_targets = 30;
  const SimulatedSite one_face = SimulateSite(sim);
  Network both = one_face.network;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  ObservationSet set;
  for (const NetworkObservation& o : one_face.network.observations) {
    const Eigen::Vector3d x = one_face.network.targets[o.target].surveyed_in_site;
    const GimbalReading plunged = GimbalCommandForTarget(one_face.truth[0], x, 2);
    NetworkObservation p = o;
    p.face = 2;
    const double s = 2.0 / 3600.0;
    p.gimbal_az_deg =
        WrapDeg360(plunged.az_deg + s / std::cos(DegToRad(o.gimbal_el_deg)) * normal(rng));
    p.gimbal_el_deg = plunged.el_deg + s * normal(rng);
    p.gimbal_range = plunged.range + 0.005 * normal(rng);
    both.observations.push_back(p);
  }
  for (const NetworkObservation& o : both.observations) {
    Observation reading;
    reading.gimbal_az_deg = o.gimbal_az_deg;
    reading.gimbal_el_deg = o.gimbal_el_deg;
    reading.gimbal_range = o.gimbal_range;
    reading.face = static_cast<std::int16_t>(o.face);
    reading.target_in_local = both.targets[o.target].surveyed_in_site;
    set.Add(reading, both.targets[o.target].id);
  }
  const NetworkResult one = AdjustNetwork(one_face.network, NetworkOptions());
  const NetworkResult two = AdjustNetwork(both, NetworkOptions());
  CalibrateOptions options;
  options.refine.loss = LossType::kNone;
  options.refine.sigma_arcsec = 2.0;
  options.refine.sigma_range = 0.005;
  options.refine.terms = both.trackers[0].terms;
  CalibrationRecord record;
  CalibrateSummary summary;
  Calibrate(options, set, &record, &summary);
  ASSERT_TRUE(record.usable);
  const NetworkTracker& tracker = both.trackers[0];
  const Eigen::VectorXd ours = Values(tracker, two.trackers[0].calibration, one_face.truth[0]);
  const Eigen::VectorXd theirs = Values(tracker, record.calibration, one_face.truth[0]);
  for (int p = 0; p < ours.size(); ++p) {
    const double sigma = std::sqrt((*record.full_covariance)(p, p));
    EXPECT_LT(std::abs(ours[p] - theirs[p]), 1e-4 * sigma) << p;
  }
  for (int p : {7, 8}) {  // CA, NPAE
    const double with_one = std::sqrt(one.trackers[0].covariance_with_terms(p, p));
    const double with_two = std::sqrt(two.trackers[0].covariance_with_terms(p, p));
    EXPECT_LT(with_two, 0.5 * with_one) << p;
  }
  // The site report lists each tracker's terms.
  const std::string report = RenderNetworkReport(both, two);
  EXPECT_NE(report.find("<th>terms</th>"), std::string::npos);
  EXPECT_NE(report.find("NPAE "), std::string::npos);
}

// Over several sites of three trackers with 2 cm known targets: every term is recovered, its
// normalised error's spread near 1 (the covariance with the terms is the errors').
TEST(NetworkTerms, ASitesTermsAreRecoveredWithinTheirSigmas) {
  double sum = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const SimulatedSite site = SimulateSite(SiteWithTerms(3, seed));
    const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
    ASSERT_TRUE(r.converged) << seed;
    for (size_t k = 0; k < r.trackers.size(); ++k) {
      const NetworkTracker& tracker = site.network.trackers[k];
      const Eigen::VectorXd e = Values(tracker, r.trackers[k].calibration, site.truth[k]) -
                                Values(tracker, site.truth[k], site.truth[k]);
      const Eigen::MatrixXd& c = r.trackers[k].covariance_with_terms;
      for (int p = 0; p < e.size(); ++p) {
        const double z = e[p] / std::sqrt(c(p, p));
        EXPECT_LT(std::abs(z), 4.5) << "seed " << seed << " tracker " << k << " parameter " << p;
        sum += z * z, ++n;
      }
    }
  }
  // 396 normalised errors: their SD within +-12% of 1 at about 3.4 standard errors.
  const double sd = std::sqrt(sum / n);
  EXPECT_GT(sd, 0.88);
  EXPECT_LT(sd, 1.12);
}

TEST(NetworkTerms, ATermTheTruthHasAndTheFitLacksShowsInTheVariance) {
  // The same site fitted without the terms: its residuals carry them (sigma0 well above 1).
  SimulatedSite site = SimulateSite(SiteWithTerms(3, 5));
  const NetworkResult with = AdjustNetwork(site.network, NetworkOptions());
  for (NetworkTracker& t : site.network.trackers) t.terms.clear();
  const NetworkResult without = AdjustNetwork(site.network, NetworkOptions());
  EXPECT_LT(std::sqrt(with.variance_factor), 1.2);
  EXPECT_GT(std::sqrt(without.variance_factor), 1.3);
  EXPECT_EQ(with.tracker_covariance.rows(), 3 * 11);
  EXPECT_EQ(without.tracker_covariance.rows(), 3 * 7);
}

// A term of |t| < 2 has calibrate's warning, with its tracker; a significant one has none.
TEST(NetworkTerms, ATermTheDataBarelyDetermineIsWarnedOf) {
  SimulatedSite site = SimulateSite(SiteWithTerms(3, 6));
  for (NetworkTracker& t : site.network.trackers) t.terms.Set(kTermTX);  // its truth is 0
  const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
  int insignificant = 0;
  for (size_t k = 0; k < r.trackers.size(); ++k)
    for (const TermEstimate& e : r.trackers[k].terms) {
      const std::string start =
          "tracker '" + site.network.trackers[k].name + "': " + e.name() + " is not significant";
      bool warned = false;
      for (const std::string& w : r.warnings) warned = warned || w.rfind(start, 0) == 0;
      EXPECT_EQ(warned, std::abs(*e.t_statistic()) < 2.0) << start;
      insignificant += warned;
    }
  EXPECT_GE(insignificant, 1);  // TX's, at least one of three
}

TEST(NetworkTerms, OnlyTheTrackersThatListTermsFitThem) {
  SimulatedSite site = SimulateSite(SiteWithTerms(3, 8));
  site.network.trackers[1].terms.clear();  // its truth has them: its fit absorbs what it can
  site.network.trackers[2].terms.clear();
  site.network.trackers[2].terms.Set(kTermRC);
  const NetworkResult r = AdjustNetwork(site.network, NetworkOptions());
  EXPECT_EQ(r.tracker_covariance.rows(), 11 + 7 + 8);
  EXPECT_EQ(r.trackers[0].terms.size(), 4u);
  EXPECT_TRUE(r.trackers[1].terms.empty());
  EXPECT_EQ(r.trackers[1].calibration.TermValue(kTermCA), 0.0);  // held at 0
  ASSERT_EQ(r.trackers[2].terms.size(), 1u);
  EXPECT_GT(*r.trackers[2].terms[0].sigma.value, 0.0);
  // (The others' missing terms bias their shared unknown targets, and so every fit: a term's
  // recovery is ASitesTermsAreRecoveredWithinTheirSigmas'.)
  for (const TermEstimate& e : r.trackers[0].terms) EXPECT_GT(*e.sigma.value, 0.0) << e.name();
}

// The whitened residuals of a reading by the model's functions (calibration.h): the target's
// direction in the gimbal frame against the reading's rigorous direction (its azimuth on the sky
// and elevation, over the sigma), and the range against the corrected reading.
std::vector<double> WhitenedReading(const NetworkTracker& tracker, const NetworkObservation& o,
                                    const Calibration& c, const Eigen::Vector3d& x) {
  const Eigen::Vector3d p =
      c.local_from_gimbal.transpose() * (tracker.local_from_site * (x - tracker.nominal_in_site)) -
      c.translation_in_gimbal;
  const AzEl seen = AzElFromVector(p, tracker.convention);
  const AzEl measured = AzElFromVector(
      GimbalDirectionOfReading(c, o.gimbal_az_deg, o.gimbal_el_deg), tracker.convention);
  std::vector<double> r = {WrapDeg180(seen.az_deg - measured.az_deg) *
                               std::cos(DegToRad(measured.el_deg)) * 3600.0 / tracker.sigma_arcsec,
                           (seen.el_deg - measured.el_deg) * 3600.0 / tracker.sigma_arcsec};
  if (std::isfinite(o.gimbal_range))
    r.push_back((p.norm() - c.range_terms.Corrected(o.gimbal_range)) / tracker.sigma_range);
  return r;
}

// Parameter p of a tracker's block (NumTrackerParameters() order) moved by h.
Calibration Moved(const NetworkTracker& tracker, Calibration c, int p, double h) {
  if (p >= 7) {
    const int t = TrackerTermIds(tracker)[p - 7];
    c.SetTermValue(t, c.TermValue(t) + h);
    return c;
  }
  Eigen::Matrix<double, 7, 1> v = c.ParameterVector();
  v[p] += h;
  Calibration m =
      Calibration::FromParameters({v[0], v[1], v[2]}, v.segment<3>(3), v[6], c.convention);
  m.terms = c.terms, m.range_terms = c.range_terms;
  return m;
}

// The dense whitened design at the result by central differences (the trackers' blocks, then
// each free target's 3, then the priors' rows): the a priori covariance of every parameter and
// each reading's smallest redundancy number 1 - a^T N^-1 a.
TEST(NetworkTerms, CovarianceAndRedundancyEqualADenseProblemsFromTheModel) {
  SiteSimulationOptions sim = SiteWithTerms(2, 21);
  sim.num_targets = 24;
  sim.terms.push_back({kTermRS, 40.0});
  const SimulatedSite site = SimulateSite(sim);
  const Network& network = site.network;
  const NetworkResult result = AdjustNetwork(network, NetworkOptions());
  const int nt = static_cast<int>(network.trackers.size());
  int u = TrackerParameterOffset(network.trackers, nt);
  std::vector<int> column(network.targets.size(), -1);
  for (size_t j = 0; j < network.targets.size(); ++j)
    if (!network.targets[j].known || network.targets[j].sigma > 0.0) column[j] = u, u += 3;
  std::vector<Eigen::VectorXd> rows;
  std::vector<int> row_reading;
  for (size_t i = 0; i < network.observations.size(); ++i) {
    const NetworkObservation& o = network.observations[i];
    const NetworkTracker& tracker = network.trackers[o.tracker];
    const Calibration& c = result.trackers[o.tracker].calibration;
    const Eigen::Vector3d x = result.targets[o.target].position_in_site;
    const int m = std::isfinite(o.gimbal_range) ? 3 : 2;
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(m, u);
    const int offset = TrackerParameterOffset(network.trackers, o.tracker);
    for (int p = 0; p < NumTrackerParameters(tracker); ++p) {
      const double h = p < 7 ? 1e-6 : 1e-3;
      const auto rp = WhitenedReading(tracker, o, Moved(tracker, c, p, h), x);
      const auto rm = WhitenedReading(tracker, o, Moved(tracker, c, p, -h), x);
      for (int r = 0; r < m; ++r) a(r, offset + p) = (rp[r] - rm[r]) / (2 * h);
    }
    for (int p = 0; p < 3 && column[o.target] >= 0; ++p) {
      Eigen::Vector3d plus = x, minus = x;
      plus[p] += 1e-4, minus[p] -= 1e-4;
      const auto rp = WhitenedReading(tracker, o, c, plus);
      const auto rm = WhitenedReading(tracker, o, c, minus);
      for (int r = 0; r < m; ++r) a(r, column[o.target] + p) = (rp[r] - rm[r]) / 2e-4;
    }
    for (int r = 0; r < m; ++r) rows.push_back(a.row(r).transpose()), row_reading.push_back(i);
  }
  for (size_t j = 0; j < network.targets.size(); ++j) {
    if (!network.targets[j].known || column[j] < 0) continue;
    for (int p = 0; p < 3; ++p) {
      Eigen::VectorXd a = Eigen::VectorXd::Zero(u);
      a[column[j] + p] = 1.0 / network.targets[j].SigmaInSite()[p];
      rows.push_back(a), row_reading.push_back(-1);
    }
  }
  Eigen::MatrixXd design(rows.size(), u);
  for (size_t r = 0; r < rows.size(); ++r) design.row(r) = rows[r].transpose();
  const Eigen::MatrixXd n_inv = (design.transpose() * design).inverse();
  const int trackers_size = TrackerParameterOffset(network.trackers, nt);
  for (int a = 0; a < trackers_size; ++a) {
    const double dense = std::sqrt(n_inv(a, a) * result.variance_factor);
    EXPECT_NEAR(std::sqrt(result.tracker_covariance(a, a)), dense, 2e-3 * dense) << a;
  }
  std::vector<double> smallest(network.observations.size(), 1.0);
  for (size_t r = 0; r < rows.size(); ++r)
    if (row_reading[r] >= 0)
      smallest[row_reading[r]] =
          std::min(smallest[row_reading[r]], 1.0 - rows[r].dot(n_inv * rows[r]));
  for (size_t i = 0; i < network.observations.size(); ++i)
    EXPECT_NEAR(result.readings[i].redundancy, smallest[i], 2e-3) << i;
}

TEST(NetworkTerms, WhatTheNetworkCannotDetermineIsNamed) {
  SiteSimulationOptions sim = SiteWithTerms(2, 4);
  sim.ranges = false;
  SimulatedSite site = SimulateSite(sim);
  try {
    AdjustNetwork(site.network, NetworkOptions());
    FAIL() << "RC without ranges";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("RC needs laser ranges"), std::string::npos) << e.what();
  }
  // Every target at one elevation: TF cos E is an elevation offset, as the pitch offset d.
  sim = SiteWithTerms(1, 4);  // at the origin: every target at 5 deg
  sim.min_el_deg = sim.max_el_deg = 5.0;
  site = SimulateSite(sim);
  try {
    AdjustNetwork(site.network, NetworkOptions());
    FAIL() << "TF at one elevation";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not determine"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("TF"), std::string::npos) << e.what();
  }
}

TEST(NetworkTerms, IntersectionPropagatesTheTermsCovariance) {
  // The site's files written and read back: trackers.csv lists the terms, network.json carries
  // the terms and their covariance, and a target seen by two trackers without ranges is located
  // within its stated covariance.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("eocal_network_terms_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const SimulatedSite site = SimulateSite(SiteWithTerms(3, 9));
  WriteSimulatedSite(site, dir.string());
  std::ifstream trackers_csv(dir / "trackers.csv");
  std::string header;
  std::getline(trackers_csv, header);
  EXPECT_NE(header.find(",terms"), std::string::npos);
  const Network read = ReadNetwork((dir / "observations.csv").string(),
                                   (dir / "targets.csv").string(), (dir / "trackers.csv").string());
  ASSERT_EQ(read.trackers[0].terms.size(), 4);
  const NetworkResult result = AdjustNetwork(read, NetworkOptions());
  const std::string json = FormatNetworkJson(read, result);
  {
    std::ofstream out(dir / "network.json");
    out << json;
  }
  const NetworkCalibration n = ReadNetworkCalibration((dir / "network.json").string());
  ASSERT_EQ(n.tracker_covariance.rows(), 3 * 11);
  EXPECT_NEAR(n.calibrations[1].TermValue(kTermCA),
              result.trackers[1].calibration.TermValue(kTermCA), 1e-6);
  int within = 0, count = 0;
  for (size_t j = 0; j < read.targets.size(); ++j) {
    if (read.targets[j].known) continue;
    std::vector<NetworkReading> readings;
    for (const NetworkObservation& o : read.observations)
      if (o.target == static_cast<int>(j) && o.tracker < 2)
        readings.push_back({o.tracker, o.gimbal_az_deg, o.gimbal_el_deg, NAN, 1});
    const Intersection x = IntersectReadings(n, readings);
    const Eigen::Vector3d e = x.position_in_site - site.true_targets[j];
    within += e.dot(x.covariance.inverse() * e) < 11.34;  // chi2(3) at 99%
    ++count;
  }
  EXPECT_GE(within, count - 2) << count;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace eocal
