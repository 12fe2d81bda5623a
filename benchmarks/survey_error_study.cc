// The accuracy study's errors-in-variables section: reference targets surveyed with an error
// (ObservationSet::reference_sigma, the CSV's ref_sigma_m). Each trial simulates one survey whose
// surveyed target positions carry 2 cm per axis of noise, fits it twice with eocal (declaring
// the survey sigma, and as today taking the targets as exact), and compares both with the
// Cramér-Rao bound of the errors-in-variables model. The bound is computed here, from this
// file's own measurement model and numerical derivatives (not from eocal's residuals or
// covariance): for each observation the Jacobian J_theta of its (azimuth on the sky, elevation,
// range) over the 7 parameters and J_X over the target's position; the target is a nuisance
// parameter with its prior, and its elimination (Woodbury) leaves the information
// J_theta^T (C + sigma_X^2 J_X J_X^T)^-1 J_theta, C the readings' covariance.
#include "survey_error_study.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "eocal/calibrate.h"
#include "eocal/network.h"
#include "eocal/shared_targets.h"
#include "eocal/simulate.h"

namespace {

using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat7 = Eigen::Matrix<double, 7, 7>;
const char* kNames[7] = {"roll", "pitch", "yaw", "tx", "ty", "tz", "pitch offset d"};
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// The conventions.md model, written out again: R = Rz(yaw) Ry(pitch) Rx(roll), p = R^T X - T,
// the reading (az clockwise from North, el - d, |p|), as (az cos el, el, range) so that the
// angles are on the sky. theta = (roll, pitch, yaw deg, tx, ty, tz, d deg).
Eigen::Vector3d Reading(const Vec7& theta, const Eigen::Vector3d& x) {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(theta[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(theta[1] * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(theta[0] * kDeg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d p = r.transpose() * x - theta.segment<3>(3);
  const double el = std::atan2(p.z(), std::hypot(p.x(), p.y()));
  return {std::atan2(p.x(), p.y()), el - theta[6] * kDeg, p.norm()};
}

// The reading's difference, the azimuth wrapped and scaled by cos el (on the sky).
Eigen::Vector3d Difference(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double cos_el) {
  return {std::remainder(a[0] - b[0], 2 * kPi) * cos_el, a[1] - b[1], a[2] - b[2]};
}

// The errors-in-variables Fisher information of a survey at the truth.
Mat7 FisherInformation(const eocal::ObservationSet& set, const Vec7& theta, double sigma_rad,
                       double sigma_range, double sigma_x, bool ranges) {
  Mat7 info = Mat7::Zero();
  const int rows = ranges ? 3 : 2;
  for (const eocal::Observation& o : set.observations) {
    const Eigen::Vector3d x = o.target_in_local;  // the surveyed position: the truth's neighbour
    const Eigen::Vector3d h0 = Reading(theta, x);
    const double cos_el = std::cos(h0[1]);
    Eigen::Matrix<double, 3, 7> jt;
    for (int k = 0; k < 7; ++k) {
      const double step = 1e-6;  // deg or m
      Vec7 a = theta, b = theta;
      a[k] += step, b[k] -= step;
      jt.col(k) = Difference(Reading(a, x), Reading(b, x), cos_el) / (2 * step);
    }
    Eigen::Matrix3d jx;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d a = x, b = x;
      a[k] += 1e-4, b[k] -= 1e-4;
      jx.col(k) = Difference(Reading(theta, a), Reading(theta, b), cos_el) / 2e-4;
    }
    const Eigen::Vector3d reading_variance(sigma_rad * sigma_rad, sigma_rad * sigma_rad,
                                           sigma_range * sigma_range);
    const Eigen::MatrixXd c = Eigen::MatrixXd(reading_variance.head(rows).asDiagonal()) +
                              sigma_x * sigma_x * jx.topRows(rows) * jx.topRows(rows).transpose();
    info += jt.topRows(rows).transpose() * c.llt().solve(jt.topRows(rows));
  }
  return info;
}

struct Accumulator {
  Vec7 sum_sq = Vec7::Zero(), norm_sum = Vec7::Zero(), norm_sum_sq = Vec7::Zero();
  int count = 0, failures = 0, global_test_rejections = 0;

  void Add(const Vec7& error, const Vec7& sigma, bool global_test_rejected) {
    sum_sq += error.cwiseProduct(error);
    const Vec7 z = error.cwiseQuotient(sigma);
    norm_sum += z;
    norm_sum_sq += z.cwiseProduct(z);
    ++count;
    global_test_rejections += global_test_rejected;
  }
  Vec7 Rmse() const { return (sum_sq / count).cwiseSqrt(); }
  Vec7 NormalisedSd() const {
    const Vec7 mean = norm_sum / count;
    return ((norm_sum_sq / count - mean.cwiseProduct(mean)) * count / (count - 1.0)).cwiseSqrt();
  }
};

// Fits `set` with eocal (plain least squares, the true sigmas) and adds its error to `acc`.
void FitAndAdd(const eocal::ObservationSet& set, const eocal::SimulationOptions& sim,
               const eocal::Calibration& truth, Accumulator* acc) {
  eocal::CalibrateOptions o;
  o.include_residuals = false;
  o.refine.loss = eocal::LossType::kNone;
  o.refine.sigma_arcsec = sim.angle_noise_arcsec;
  o.refine.sigma_range = sim.range_noise;
  try {
    eocal::CalibrationRecord record;
    eocal::Calibrate(o, set, &record, nullptr);
    if (!record.covariance || !record.refinement) throw eocal::Error("no covariance");
    Vec7 e = record.calibration.ParameterVector() - truth.ParameterVector();
    for (int k = 0; k < 3; ++k) e[k] = std::remainder(e[k], 360.0);
    const Vec7 sigma = record.covariance->diagonal().cwiseSqrt();
    acc->Add(e, sigma, !record.refinement->summary.global_test.accepted);
  } catch (const eocal::Error&) {
    ++acc->failures;
  }
}

double Unit(int k) { return (k <= 2 || k == 6) ? 3600.0 : 1000.0; }
const char* UnitName(int k) { return (k <= 2 || k == 6) ? "arcsec" : "mm"; }

std::string Format(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

std::string SurveyErrorSection(int trials) {
  const auto start = std::chrono::steady_clock::now();
  const eocal::Calibration truth =
      eocal::Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25),
                                         -0.05, eocal::AzimuthConvention::kNorthClockwise);
  eocal::SimulationOptions sim;
  sim.num_targets = 120;
  sim.min_range = 100.0;
  sim.max_range = 1500.0;
  sim.angle_noise_arcsec = 2.0;
  sim.range_noise = 0.005;
  sim.position_noise = 0.02;
  sim.declare_position_noise = true;
  const double sigma_rad = sim.angle_noise_arcsec / 3600.0 * kDeg;
  Accumulator declared, exact;
  Vec7 crb_sum = Vec7::Zero();
  for (int trial = 0; trial < trials; ++trial) {
    sim.seed = 300000 + trial;
    const eocal::SimulatedSurvey survey = eocal::Simulate(sim, truth);
    FitAndAdd(survey.observations, sim, truth, &declared);
    eocal::ObservationSet as_exact = survey.observations;
    as_exact.reference_sigma.clear();
    FitAndAdd(as_exact, sim, truth, &exact);
    const Mat7 info = FisherInformation(survey.observations, truth.ParameterVector(), sigma_rad,
                                        sim.range_noise, sim.position_noise, true);
    crb_sum += info.inverse().diagonal();
  }
  const Vec7 crb = (crb_sum / trials).cwiseSqrt();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "%-20s ... %.1f s\n", "surveyed targets", seconds);

  std::string md = "## Targets surveyed with an error (errors-in-variables)\n\n";
  md += std::to_string(trials) +
        " simulated surveys (seeds 300000...): 120 targets at 100-1500 m, 2 arcsec angles, 5 mm "
        "laser ranges, each target's surveyed position off its truth by 2 cm per axis (normal). "
        "`declared`: the fit is told (`ref_sigma_m` = 0.02); `as exact`: today's fit of the same "
        "surveys without the column. **CRB**: the Cramér-Rao bound of the errors-in-variables "
        "model (targets as nuisance parameters with their survey prior), from this study's own "
        "model and numerical derivatives (benchmarks/survey_error_study.cc), not from eocal's "
        "covariance. **z SD**: the standard deviation over the surveys of the error divided by "
        "the sigma eocal reports (1 when the sigmas are right). Goal: RMSE at most 1.05 CRB, z "
        "SD in 0.95-1.05 (0.9-1.1 for the issue to be done); with 300 surveys an RMSE ratio or "
        "a z SD is itself uncertain by about 4%.\n\n";
  md +=
      "| parameter | unit | CRB | RMSE declared | RMSE/CRB | z SD declared | RMSE as exact | "
      "RMSE/CRB | z SD as exact |\n|---|---|---|---|---|---|---|---|---|\n";
  const Vec7 rd = declared.Rmse(), re = exact.Rmse();
  const Vec7 zd = declared.NormalisedSd(), ze = exact.NormalisedSd();
  for (int k = 0; k < 7; ++k) {
    md += std::string("| ") + kNames[k] + " | " + UnitName(k) + " | " +
          Format("%.3f", crb[k] * Unit(k)) + " | " + Format("%.3f", rd[k] * Unit(k)) + " | " +
          Format("%.3f", rd[k] / crb[k]) + " | " + Format("%.3f", zd[k]) + " | " +
          Format("%.3f", re[k] * Unit(k)) + " | " + Format("%.3f", re[k] / crb[k]) + " | " +
          Format("%.3f", ze[k]) + " |\n";
  }
  md += "\nGlobal test rejected (alpha 0.05): declared " +
        std::to_string(declared.global_test_rejections) + " of " + std::to_string(declared.count) +
        ", as exact " + std::to_string(exact.global_test_rejections) + " of " +
        std::to_string(exact.count) + ". Failed fits: declared " +
        std::to_string(declared.failures) + ", as exact " + std::to_string(exact.failures) +
        ".\n\n";
  return md;
}

namespace {

// The network's Fisher information at the truth of a site: the trackers' P parameters each
// (their values by `theta_of` of the truth, their readings by `reading`) and every target's
// position, with the readings' information (this file's model) and the known targets' priors;
// its inverse is the network's Cramér-Rao bound.
template <int P, typename ThetaOf, typename ReadingOf>
Eigen::MatrixXd NetworkFisherOf(const eocal::SimulatedSite& site, double sigma_rad,
                                double sigma_range, ThetaOf theta_of, ReadingOf reading) {
  using Theta = Eigen::Matrix<double, P, 1>;
  const eocal::Network& n = site.network;
  const int nt = static_cast<int>(n.trackers.size()), nx = static_cast<int>(n.targets.size());
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(P * nt + 3 * nx, P * nt + 3 * nx);
  const Eigen::Vector3d w(1 / (sigma_rad * sigma_rad), 1 / (sigma_rad * sigma_rad),
                          1 / (sigma_range * sigma_range));
  for (const eocal::NetworkObservation& o : n.observations) {
    const Theta theta = theta_of(site.truth[o.tracker]);
    const Eigen::Vector3d x = site.true_targets[o.target] - n.trackers[o.tracker].nominal_in_site;
    const double cos_el = std::cos(reading(theta, x)[1]);
    Eigen::Matrix<double, 3, P + 3> j;
    for (int k = 0; k < P + 3; ++k) {
      Theta ta = theta, tb = theta;
      Eigen::Vector3d xa = x, xb = x;
      const double step = k < P ? 1e-6 : 1e-4;
      if (k < P)
        ta[k] += step, tb[k] -= step;
      else
        xa[k - P] += step, xb[k - P] -= step;
      j.col(k) = Difference(reading(ta, xa), reading(tb, xb), cos_el) / (2 * step);
    }
    const Eigen::Matrix<double, P + 3, P + 3> block = j.transpose() * w.asDiagonal() * j;
    const int a = P * o.tracker, b = P * nt + 3 * o.target;
    info.block<P, P>(a, a) += block.template topLeftCorner<P, P>();
    info.block<3, 3>(b, b) += block.template bottomRightCorner<3, 3>();
    info.block<P, 3>(a, b) += block.template topRightCorner<P, 3>();
    info.block<3, P>(b, a) += block.template bottomLeftCorner<3, P>();
  }
  for (int t = 0; t < nx; ++t)
    if (n.targets[t].known)
      info.block<3, 3>(P * nt + 3 * t, P * nt + 3 * t).diagonal().array() +=
          1.0 / (n.targets[t].sigma * n.targets[t].sigma);
  return info;
}

Eigen::MatrixXd NetworkFisher(const eocal::SimulatedSite& site, double sigma_rad,
                              double sigma_range) {
  return NetworkFisherOf<7>(
      site, sigma_rad, sigma_range, [](const eocal::Calibration& c) { return c.ParameterVector(); },
      [](const Vec7& theta, const Eigen::Vector3d& x) { return Reading(theta, x); });
}

// A tracker with CA, NPAE and RC: its 7 parameters, then CA and NPAE (arcsec) and RC (m).
using Vec10 = Eigen::Matrix<double, 10, 1>;

Vec10 ThetaWithTerms(const eocal::Calibration& c) {
  Vec10 theta;
  theta << c.ParameterVector(), c.TermValue(eocal::kTermCA), c.TermValue(eocal::kTermNPAE),
      c.TermValue(eocal::kTermRC);
  return theta;
}

// The reading with the terms to first order (TPOINT's, axis_terms.h: the true azimuth is the
// encoder's plus dA = -CA sec E - NPAE tan E; the true range rho + RC), this file's own model:
// the encoder azimuth az(p) + CA sec E + NPAE tan E, the laser range |p| - RC. The rigorous model
// differs by the terms' squares, 1e-4 of them here.
Eigen::Vector3d ReadingWithTerms(const Vec10& theta, const Eigen::Vector3d& x) {
  Eigen::Vector3d r = Reading(theta.head<7>(), x);
  const double e = r[1] + theta[6] * kDeg;  // the true elevation
  const double ca = theta[7] / 3600.0 * kDeg, npae = theta[8] / 3600.0 * kDeg;
  r[0] += ca / std::cos(e) + npae * std::tan(e);
  r[2] -= theta[9];
  return r;
}

// The table's rows of the trackers' 7 parameters, pooled: CRB, RMSE, their ratio, z SD.
std::string TrackerRows(const Accumulator& trackers, const Vec7& crb_t) {
  std::string md;
  const Vec7 rt = trackers.Rmse(), zt = trackers.NormalisedSd();
  for (int k = 0; k < 7; ++k)
    md += std::string("| tracker ") + kNames[k] + " | " + UnitName(k) + " | " +
          Format("%.3f", crb_t[k] * Unit(k)) + " | " + Format("%.3f", rt[k] * Unit(k)) + " | " +
          Format("%.3f", rt[k] / crb_t[k]) + " | " + Format("%.3f", zt[k]) + " |\n";
  return md;
}

}  // namespace

std::string NetworkSection(int trials) {
  const auto start = std::chrono::steady_clock::now();
  Accumulator trackers, targets;  // 7 parameters; 3 axes (in the first 3 slots)
  Vec7 crb_t = Vec7::Zero(), crb_x = Vec7::Zero();
  int unknown_total = 0, within = 0;
  for (int trial = 0; trial < trials; ++trial) {
    eocal::SiteSimulationOptions sim;  // 3 trackers, 20 known (2 cm) and 40 unknown targets
    sim.seed = 400000 + trial;
    const eocal::SimulatedSite site = eocal::SimulateSite(sim);
    const eocal::NetworkResult r = eocal::AdjustNetwork(site.network, eocal::NetworkOptions());
    const Eigen::MatrixXd crb =
        NetworkFisher(site, sim.angle_noise_arcsec / 3600.0 * kDeg, sim.range_noise).inverse();
    const int nt = sim.num_trackers;
    for (int k = 0; k < nt; ++k) {
      Vec7 e = r.trackers[k].calibration.ParameterVector() - site.truth[k].ParameterVector();
      for (int a = 0; a < 3; ++a) e[a] = std::remainder(e[a], 360.0);
      trackers.Add(e, r.trackers[k].covariance.diagonal().cwiseSqrt(), false);
      crb_t += crb.diagonal().segment<7>(7 * k);
    }
    for (size_t j = 0; j < site.true_targets.size(); ++j) {
      if (site.network.targets[j].known) continue;
      Vec7 e = Vec7::Zero(), sigma = Vec7::Ones();
      e.head<3>() = r.targets[j].position_in_site - site.true_targets[j];
      sigma.head<3>() = r.targets[j].covariance.diagonal().cwiseSqrt();
      targets.Add(e, sigma, false);
      crb_x.head<3>() += crb.diagonal().segment<3>(7 * nt + 3 * static_cast<int>(j));
      ++unknown_total;
      within += (e.head<3>().cwiseQuotient(sigma.head<3>()).cwiseAbs().maxCoeff() < 3.0);
    }
  }
  crb_t = (crb_t / trackers.count).cwiseSqrt();
  crb_x = (crb_x / targets.count).cwiseSqrt();
  std::fprintf(stderr, "%-20s ... %.1f s\n", "network",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  std::string md = "## A network: 3 trackers, 20 known and 40 unknown targets\n\n";
  md += std::to_string(trials) +
        " simulated sites (`SimulateSite()`, seeds 400000...): 3 trackers 200 m from the site "
        "origin, each reading 60 targets at 100-1500 m (20 known, surveyed with 2 cm per axis; 40 "
        "unknown), 2 arcsec angles, 5 mm ranges; `eocal adjust`'s solver (loss none). **CRB**: "
        "the inverse of the joint Fisher information of every tracker's parameters and every "
        "target (the known ones with their priors), from this study's own model. The trackers' "
        "rows pool the 3 trackers; the targets' rows pool the unknown targets.\n\n";
  md += "| quantity | unit | CRB | RMSE | RMSE/CRB | z SD |\n|---|---|---|---|---|---|\n";
  md += TrackerRows(trackers, crb_t);
  const Vec7 rx = targets.Rmse(), zx = targets.NormalisedSd();
  const char* axes[3] = {"east", "north", "up"};
  for (int a = 0; a < 3; ++a)
    md += std::string("| unknown target ") + axes[a] + " | mm | " +
          Format("%.3f", crb_x[a] * 1000) + " | " + Format("%.3f", rx[a] * 1000) + " | " +
          Format("%.3f", rx[a] / crb_x[a]) + " | " + Format("%.3f", zx[a]) + " |\n";
  md += "\nUnknown targets within 3 sigma on every axis: " + std::to_string(within) + " of " +
        std::to_string(unknown_total) + " (" + Format("%.2f", 100.0 * within / unknown_total) +
        "%).\n\n";
  return md;
}

std::string NetworkTermsSection(int trials) {
  const auto start = std::chrono::steady_clock::now();
  Accumulator trackers, terms;  // 7 parameters; CA, NPAE, RC (in the first 3 slots)
  Vec7 crb_t = Vec7::Zero(), crb_terms = Vec7::Zero();
  int failures = 0;
  for (int trial = 0; trial < trials; ++trial) {
    eocal::SiteSimulationOptions sim;  // 3 trackers, 20 known (2 cm) and 40 unknown targets
    sim.max_el_deg = 50.0;             // CA and NPAE told apart by the elevation's spread
    sim.terms = {{eocal::kTermCA, 25.0}, {eocal::kTermNPAE, -18.0}, {eocal::kTermRC, 0.03}};
    sim.seed = 700000 + trial;
    const eocal::SimulatedSite site = eocal::SimulateSite(sim);
    eocal::NetworkResult r;
    try {
      r = eocal::AdjustNetwork(site.network, eocal::NetworkOptions());
    } catch (const eocal::Error&) {
      ++failures;
      continue;
    }
    const Eigen::MatrixXd crb =
        NetworkFisherOf<10>(site, sim.angle_noise_arcsec / 3600.0 * kDeg, sim.range_noise,
                            ThetaWithTerms, ReadingWithTerms)
            .inverse();
    for (int k = 0; k < sim.num_trackers; ++k) {
      const Vec10 e10 = ThetaWithTerms(r.trackers[k].calibration) - ThetaWithTerms(site.truth[k]);
      Vec7 e = e10.head<7>();
      for (int a = 0; a < 3; ++a) e[a] = std::remainder(e[a], 360.0);
      const Eigen::VectorXd sigma = r.trackers[k].covariance_with_terms.diagonal().cwiseSqrt();
      trackers.Add(e, sigma.head<7>(), false);
      Vec7 e_terms = Vec7::Zero(), sigma_terms = Vec7::Ones();
      e_terms.head<3>() = e10.tail<3>();
      sigma_terms.head<3>() = sigma.tail<3>();
      terms.Add(e_terms, sigma_terms, false);
      crb_t += crb.diagonal().segment<7>(10 * k);
      crb_terms.head<3>() += crb.diagonal().segment<3>(10 * k + 7);
    }
  }
  crb_t = (crb_t / trackers.count).cwiseSqrt();
  crb_terms = (crb_terms / terms.count).cwiseSqrt();
  std::fprintf(stderr, "%-20s ... %.1f s\n", "network with terms",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  std::string md = "## A network with axis and range terms: 3 trackers with CA, NPAE and RC\n\n";
  md += std::to_string(trials) +
        " simulated sites (seeds 700000...), as the network's above with elevations to 50 deg "
        "and every tracker's truth and fit with CA 25 arcsec, NPAE -18 arcsec and RC 3 cm "
        "(trackers.csv `terms`). **CRB**: the inverse of the joint Fisher information of every "
        "tracker's 10 parameters and every target, from this study's own model with the terms to "
        "first order (TPOINT's dA = -CA sec E - NPAE tan E; the range's constant). The rows pool "
        "the 3 trackers. Failed fits: " +
        std::to_string(failures) + ".\n\n";
  md += "| quantity | unit | CRB | RMSE | RMSE/CRB | z SD |\n|---|---|---|---|---|---|\n";
  md += TrackerRows(trackers, crb_t);
  const Vec7 rx = terms.Rmse(), zx = terms.NormalisedSd();
  const char* names[3] = {"CA", "NPAE", "RC"};
  const char* units[3] = {"arcsec", "arcsec", "mm"};
  const double scale[3] = {1.0, 1.0, 1000.0};
  for (int a = 0; a < 3; ++a)
    md += std::string("| tracker ") + names[a] + " | " + units[a] + " | " +
          Format("%.3f", crb_terms[a] * scale[a]) + " | " + Format("%.3f", rx[a] * scale[a]) +
          " | " + Format("%.3f", rx[a] / crb_terms[a]) + " | " + Format("%.3f", zx[a]) + " |\n";
  return md + "\n";
}

namespace {

// One row of the verdict's table: sites with ranges or not, blunders up to `size_deg`.
std::string VerdictRow(int trials, bool ranges, double size_deg) {
  int blunders = 0, found = 0, clean_on_blundered = 0, clean_elsewhere = 0, sites_elsewhere = 0;
  for (int trial = 0; trial < trials; ++trial) {
    eocal::SiteSimulationOptions sim;  // 3 trackers, 20 known (2 cm) and 40 unknown targets
    sim.angle_noise_arcsec = 2.0;
    sim.outlier_fraction = 0.03;
    sim.outlier_size_deg = size_deg;
    sim.ranges = ranges;
    sim.seed = 500000 + trial;
    const eocal::SimulatedSite site = eocal::SimulateSite(sim);
    eocal::NetworkOptions options;
    options.loss = eocal::LossType::kCauchy;  // `eocal adjust`'s default, with the refit
    const eocal::NetworkResult r = eocal::AdjustNetwork(site.network, options);
    std::vector<char> blundered(site.network.targets.size(), 0);
    for (size_t i = 0; i < r.readings.size(); ++i)
      if (site.is_outlier[i]) blundered[site.network.observations[i].target] = 1;
    int elsewhere = 0;
    for (size_t i = 0; i < r.readings.size(); ++i) {
      blunders += site.is_outlier[i];
      found += site.is_outlier[i] && r.readings[i].outlier;
      if (site.is_outlier[i] || !r.readings[i].outlier) continue;
      if (blundered[site.network.observations[i].target])
        ++clean_on_blundered;
      else
        ++elsewhere;
    }
    clean_elsewhere += elsewhere;
    sites_elsewhere += elsewhere > 0;
  }
  const double sigmas = size_deg * 3600.0 / 2.0;
  return std::string("| ") + (ranges ? "with ranges" : "angles only") + " | " +
         Format("%.0f", sigmas / 4) + "-" + Format("%.0f", sigmas) + " | " +
         std::to_string(blunders) + " | " + Format("%.1f", 100.0 * found / blunders) + "% | " +
         std::to_string(clean_on_blundered) + " | " + std::to_string(clean_elsewhere) + " (" +
         std::to_string(sites_elsewhere) + " sites) |\n";
}

}  // namespace

std::string VerdictSection(int trials) {
  const auto start = std::chrono::steady_clock::now();
  std::string md = "## The network's outlier verdict\n\n";
  md += std::to_string(trials) +
        " simulated sites per row (`SimulateSite()`, seeds 500000...; the sites above, 2 "
        "arcsec angles) with 3% of the readings given a gross error in both angles (uniform in "
        "[size/4, size], random sign; `--outlier_fraction`, `--outlier_size_deg`), adjusted as "
        "`eocal adjust` does by default (Cauchy, the refit, alpha 0.001). **Found**: blunders "
        "the verdict calls outliers. **Clean flagged**: readings without a blunder called "
        "outliers, on a target that has a blundered reading (its other readings share the "
        "blunder's pull: with angles only a target of 3 readings has 3 redundant components), "
        "and elsewhere.\n\n";
  md +=
      "| readings | blunder (sigmas) | blunders | found | clean flagged, same target | clean "
      "flagged, elsewhere |\n|---|---|---|---|---|---|\n";
  for (bool ranges : {true, false})
    for (double size : {0.02, 0.005}) md += VerdictRow(trials, ranges, size);
  std::fprintf(stderr, "%-20s ... %.1f s\n", "network verdict",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return md + "\n";
}

namespace {

// A survey of one tracker, its targets read 5 times each, as calibrate reads it with per-reading
// sigmas: each reading with its target's surveyed position and sigma (ref_sigma_m).
eocal::ObservationSet PerReadingSigmas(const eocal::Network& survey) {
  eocal::ObservationSet set;
  for (const eocal::NetworkObservation& o : survey.observations) {
    const eocal::NetworkTarget& t = survey.targets[o.target];
    eocal::Observation reading;
    reading.gimbal_az_deg = o.gimbal_az_deg;
    reading.gimbal_el_deg = o.gimbal_el_deg;
    reading.gimbal_range = o.gimbal_range;
    reading.target_in_local = t.surveyed_in_site;
    set.Add(reading, t.id, t.sigma);
  }
  return set;
}

void AddError(const eocal::Calibration& estimate, const eocal::ParameterMatrix& covariance,
              const eocal::Calibration& truth, bool rejected, Accumulator* acc) {
  Vec7 e = estimate.ParameterVector() - truth.ParameterVector();
  for (int k = 0; k < 3; ++k) e[k] = std::remainder(e[k], 360.0);
  acc->Add(e, covariance.diagonal().cwiseSqrt(), rejected);
}

}  // namespace

std::string SharedTargetsSection(int trials) {
  const auto start = std::chrono::steady_clock::now();
  Accumulator shared, per_reading;
  Vec7 crb = Vec7::Zero();
  eocal::CalibrateOptions options;
  options.include_residuals = false;
  options.refine.loss = eocal::LossType::kNone;
  for (int trial = 0; trial < trials; ++trial) {
    eocal::SiteSimulationOptions sim;  // one tracker at the origin, 40 targets read 5 times
    sim.num_trackers = 1;
    sim.num_targets = 40;
    sim.known_fraction = 1.0;
    sim.sightings = 5;
    sim.seed = 600000 + trial;
    const eocal::SimulatedSite site = eocal::SimulateSite(sim);
    options.refine.sigma_arcsec = sim.angle_noise_arcsec;
    options.refine.sigma_range = sim.range_noise;
    const eocal::SharedTargetsCalibration c = eocal::CalibrateWithTargets(options, site.network);
    AddError(c.record.calibration, *c.record.covariance, site.truth[0],
             !c.result.global_test.accepted, &shared);
    eocal::CalibrationRecord record;
    eocal::Calibrate(options, PerReadingSigmas(site.network), &record, nullptr);
    AddError(record.calibration, *record.covariance, site.truth[0],
             !record.refinement->summary.global_test.accepted, &per_reading);
    crb += NetworkFisher(site, sim.angle_noise_arcsec / 3600.0 * kDeg, sim.range_noise)
               .inverse()
               .diagonal()
               .head<7>();
  }
  crb = (crb / trials).cwiseSqrt();
  std::fprintf(stderr, "%-20s ... %.1f s\n", "shared targets",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  std::string md = "## One tracker, targets seen 5 times (`calibrate --targets`)\n\n";
  md += std::to_string(trials) +
        " simulated surveys (`SimulateSite()` with one tracker, seeds 600000...): 40 targets at "
        "100-1500 m surveyed with 2 cm per axis, each read 5 times (2 arcsec angles, 5 mm "
        "ranges), fitted by least squares two ways: **shared**, the targets file "
        "(`calibrate --targets`: every sighting of a target sees one position), and **per "
        "reading**, each reading with its target's `ref_sigma_m` (the survey error counted once "
        "per sighting, as if independent). **CRB**: the inverse of the Fisher information of the "
        "7 parameters and every target with its prior, from this study's own model.\n\n";
  md +=
      "| parameter | unit | CRB | shared RMSE/CRB | shared z SD | per reading RMSE/CRB | per "
      "reading z SD |\n|---|---|---|---|---|---|---|\n";
  const Vec7 rs = shared.Rmse(), zs = shared.NormalisedSd();
  const Vec7 rp = per_reading.Rmse(), zp = per_reading.NormalisedSd();
  for (int k = 0; k < 7; ++k)
    md += std::string("| ") + kNames[k] + " | " + UnitName(k) + " | " +
          Format("%.3f", crb[k] * Unit(k)) + " | " + Format("%.3f", rs[k] / crb[k]) + " | " +
          Format("%.3f", zs[k]) + " | " + Format("%.3f", rp[k] / crb[k]) + " | " +
          Format("%.3f", zp[k]) + " |\n";
  md += "\nGlobal test rejections (alpha 0.05): shared " +
        std::to_string(shared.global_test_rejections) + ", per reading " +
        std::to_string(per_reading.global_test_rejections) + " of " + std::to_string(trials) +
        ".\n\n";
  return md;
}

std::string SurveyedTargetsSections(int trials) {
  // One statement each, so that they run (and print their progress) in the study's order.
  std::string md = SurveyErrorSection(trials);
  md += SharedTargetsSection(trials);
  md += NetworkSection(trials);
  md += NetworkTermsSection(trials);
  return md + VerdictSection(trials);
}
