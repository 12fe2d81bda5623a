// The accuracy study: Monte Carlo over angle noise, number of targets, outlier fraction and
// laser ranges; the RMS error of each parameter for svd, paper, ceres (plain) and ceres (robust)
// next to the Cramér-Rao bound of the same designs. Writes OUTPUT_DIR/accuracy.md and its SVG
// plots; then the errors-in-variables study of surveyed targets (survey_error_study.h, at least
// 300 surveys). Usage: eocal_accuracy [--trials=200] [--output_dir=docs]
// [--only_surveyed_targets] (that section alone, on stdout).
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "eocal/calibrate.h"
#include "eocal/design.h"
#include "eocal/simulate.h"
#include "report/svg_plot.h"
#include "survey_error_study.h"

namespace {

using Vec7 = Eigen::Matrix<double, 7, 1>;
constexpr int kMethods = 4;
const char* kMethodNames[kMethods] = {"svd", "paper", "ceres (loss none)", "ceres (cauchy)"};
const char* kColors[kMethods] = {"#9467bd", "#ff7f0e", "#1f77b4", "#2ca02c"};

struct Cell {
  std::string group;  // "noise", "targets", "outliers", "ranges"
  std::string label;
  double x;  // value of the varied factor
  eocal::SimulationOptions sim;
};

struct CellResult {
  Vec7 rms_error[kMethods];
  Vec7 crb;  // sqrt of the mean Cramér-Rao variance
  int failures[kMethods] = {0, 0, 0, 0};
  double seconds = 0;
};

eocal::Calibration Truth() {
  return eocal::Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25),
                                            -0.05, eocal::AzimuthConvention::kNorthClockwise);
}

eocal::SimulationOptions Base() {
  eocal::SimulationOptions s;
  s.num_targets = 50;
  s.angle_noise_arcsec = 5.0;
  s.range_noise = 0.3;
  s.min_range = 100.0;
  s.max_range = 3000.0;
  s.min_el_deg = -2.0;
  s.max_el_deg = 45.0;
  s.outlier_size_deg = 1.0;
  return s;
}

Vec7 Error(const eocal::Calibration& est, const eocal::Calibration& truth) {
  Vec7 e = est.ParameterVector() - truth.ParameterVector();
  for (int k = 0; k < 3; ++k) e[k] = eocal::WrapDeg180(e[k]);
  return e;
}

CellResult Run(const Cell& cell, int trials) {
  const auto start = std::chrono::steady_clock::now();
  CellResult out;
  Vec7 sum_sq[kMethods];
  for (auto& v : sum_sq) v.setZero();
  int count[kMethods] = {0, 0, 0, 0};
  Vec7 crb_sum = Vec7::Zero();
  int crb_count = 0;
  const eocal::Calibration truth = Truth();
  for (int trial = 0; trial < trials; ++trial) {
    eocal::SimulationOptions sim = cell.sim;
    sim.seed = 100000 + trial;
    const eocal::SimulatedSurvey survey = eocal::Simulate(sim, truth);
    for (int m = 0; m < kMethods; ++m) {
      eocal::CalibrateOptions o;
      o.method = m == 0   ? eocal::Method::kSvd
                 : m == 1 ? eocal::Method::kPaper
                          : eocal::Method::kCeres;
      o.refine.paper_flow.max_iterations = 500;
      o.include_residuals = false;
      o.refine.sigma_arcsec = sim.angle_noise_arcsec;
      o.refine.sigma_range = sim.range_noise;
      o.refine.loss = m == 3 ? eocal::LossType::kCauchy : eocal::LossType::kNone;
      o.refine.compute_covariance = false;
      try {
        eocal::CalibrationRecord record;
        eocal::Calibrate(o, survey.observations, &record, nullptr);
        const Vec7 e = Error(record.calibration, truth);
        if (!e.allFinite()) throw eocal::Error("non-finite estimate");
        sum_sq[m] += e.cwiseProduct(e);
        ++count[m];
      } catch (const eocal::Error&) {
        ++out.failures[m];
      }
    }
    // The outlier-free bound of this design: Fisher information at the truth, with the true sigmas,
    // over every observation as if all were inliers.
    eocal::MeasurementSigmas sigmas;
    sigmas.angle_arcsec = sim.angle_noise_arcsec;
    sigmas.range = sim.range_noise;
    const Eigen::Matrix<double, 7, 7> info =
        eocal::FisherInformation(sigmas, survey.observations, truth);
    Eigen::FullPivLU<Eigen::Matrix<double, 7, 7>> lu(info);
    if (lu.isInvertible()) {
      crb_sum += lu.inverse().diagonal();
      ++crb_count;
    }
  }
  for (int m = 0; m < kMethods; ++m)
    out.rms_error[m] =
        count[m] > 0 ? Vec7((sum_sq[m] / count[m]).cwiseSqrt()) : Vec7::Constant(std::nan(""));
  out.crb = crb_count > 0 ? Vec7((crb_sum / crb_count).cwiseSqrt()) : Vec7::Constant(std::nan(""));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

// Parameter k in display units: arcsec for angles, mm for translations.
double Unit(int k) { return (k <= 2 || k == 6) ? 3600.0 : 1000.0; }
const char* UnitName(int k) { return (k <= 2 || k == 6) ? "arcsec" : "mm"; }
const char* kParamNames[7] = {"roll", "pitch", "yaw", "tx", "ty", "tz", "pitch offset d"};

std::string Fmt(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[32];
  if (std::abs(v) >= 1e4) {
    std::snprintf(buf, sizeof(buf), "%.3g", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.3f", v);
  }
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 200;
  std::string dir = "docs";
  bool only_surveyed_targets = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--trials=", 9) == 0)
      trials = std::atoi(argv[i] + 9);
    else if (std::strncmp(argv[i], "--output_dir=", 13) == 0)
      dir = argv[i] + 13;
    else if (std::strcmp(argv[i], "--only_surveyed_targets") == 0)
      only_surveyed_targets = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--trials=200] [--output_dir=docs] [--only_surveyed_targets]\n",
                   argv[0]);
      return 2;
    }
  }
  const int survey_trials = std::max(trials, 300);
  if (only_surveyed_targets) {
    std::fputs(SurveyedTargetsSections(survey_trials).c_str(), stdout);
    return 0;
  }
  std::vector<Cell> cells;
  for (double noise : {1.0, 5.0, 20.0}) {
    Cell c{"noise", "angle noise " + Fmt(noise).substr(0, Fmt(noise).find('.')) + " arcsec", noise,
           Base()};
    c.sim.angle_noise_arcsec = noise;
    cells.push_back(c);
  }
  for (int n : {10, 50, 200}) {
    Cell c{"targets", std::to_string(n) + " targets", static_cast<double>(n), Base()};
    c.sim.num_targets = n;
    cells.push_back(c);
  }
  for (double f : {0.0, 0.1, 0.2}) {
    Cell c{"outliers", std::to_string(static_cast<int>(f * 100)) + "% outliers", f, Base()};
    c.sim.outlier_fraction = f;
    c.sim.num_targets = 100;
    cells.push_back(c);
  }
  for (int ranges : {1, 0}) {
    Cell c{"ranges", ranges ? "with laser ranges" : "angles only", static_cast<double>(ranges),
           Base()};
    c.sim.gimbal_ranges = ranges == 1;
    cells.push_back(c);
  }
  std::vector<CellResult> results;
  for (const Cell& c : cells) {
    std::fprintf(stderr, "%-20s ...", c.label.c_str());
    results.push_back(Run(c, trials));
    std::fprintf(stderr, " %.1f s\n", results.back().seconds);
  }

  std::string md;
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d", std::gmtime(&now));
  md += "# Accuracy study\n\n";
  md += "Generated by `./scripts/accuracy` (`build/bin/eocal_accuracy --trials=" +
        std::to_string(trials) + " --output_dir=docs`) on " + date + ". Do not edit by hand.\n\n";
  md +=
      "Each cell is " + std::to_string(trials) +
      " simulated surveys (fixed seeds 100000...) with the truth roll 0.1, pitch -0.2, yaw 12 deg, "
      "T = (0.15, -0.10, 0.25) m, d = -0.05 deg. The base design: 50 targets at 100-3000 m over "
      "the "
      "full azimuth circle and -2..45 deg elevation, 5 arcsec angle noise, 0.3 m laser-range "
      "noise, no "
      "outliers; one factor is varied at a time (the outlier cells use 100 targets; outliers are "
      "gross "
      "reading errors of 0.25-1 deg on both angles). Methods: `svd` (closed form, d = 0), `paper` "
      "(the "
      "paper's flow, at most 500 passes), `ceres` with no loss and with the Cauchy loss (and the "
      "outlier refit), both with the true sigmas. **CRB**: the Cramér-Rao bound, sqrt of the mean "
      "over "
      "the trials of the diagonal of the inverse Fisher information of the same design at the "
      "truth "
      "(`eocal/design.h`), counting every observation as an inlier (the outlier-free bound). "
      "Angles in "
      "arcsec, translations in mm; RMS error over the trials.\n\n";
  md +=
      "Goal: ceres within 10% of the bound without outliers (ratio <= 1.10), and the robust ceres "
      "within 1.5x of the outlier-free bound with 20% gross outliers.\n\n";
  for (size_t c = 0; c < cells.size(); ++c) {
    const CellResult& r = results[c];
    md += "## " + cells[c].label + "\n\n| parameter | unit | CRB |";
    for (const char* m : kMethodNames) md += std::string(" ") + m + " |";
    md += " ceres/CRB | robust/CRB |\n|---|---|---|";
    for (int m = 0; m < kMethods; ++m) md += "---|";
    md += "---|---|\n";
    for (int k = 0; k < 7; ++k) {
      md += std::string("| ") + kParamNames[k] + " | " + UnitName(k) + " | " +
            Fmt(r.crb[k] * Unit(k)) + " |";
      for (int m = 0; m < kMethods; ++m) md += " " + Fmt(r.rms_error[m][k] * Unit(k)) + " |";
      md += " " + Fmt(r.rms_error[2][k] / r.crb[k]) + " | " + Fmt(r.rms_error[3][k] / r.crb[k]) +
            " |\n";
    }
    std::string failures;
    for (int m = 0; m < kMethods; ++m)
      if (r.failures[m] > 0)
        failures += std::string(" ") + kMethodNames[m] + ": " + std::to_string(r.failures[m]) + ";";
    if (!failures.empty()) md += "\nFailed trials (errors thrown):" + failures + "\n";
    md += "\n";
  }
  md += SurveyedTargetsSections(survey_trials);
  // Plots: the pitch offset's and yaw's RMS error against each varied factor.
  auto plot = [&](const std::string& group, const std::string& xlabel, bool log_x, int k,
                  const std::string& file) {
    std::vector<eocal::SvgSeries> series;
    for (int m = 0; m < kMethods + 1; ++m) {
      eocal::SvgSeries s;
      s.name = m < kMethods ? kMethodNames[m] : "Cramér-Rao bound";
      s.color = m < kMethods ? kColors[m] : "#000000";
      s.line = true;
      s.dashed = m == kMethods;
      for (size_t c = 0; c < cells.size(); ++c) {
        if (cells[c].group != group) continue;
        const double v = m < kMethods ? results[c].rms_error[m][k] : results[c].crb[k];
        s.x.push_back(group == "outliers" ? cells[c].x * 100 : cells[c].x);
        s.y.push_back(v * Unit(k));
      }
      series.push_back(s);
    }
    eocal::SvgPlotOptions o;
    o.title = std::string(kParamNames[k]) + ": RMS error against " + xlabel;
    o.xlabel = xlabel;
    o.ylabel = std::string("RMS error (") + UnitName(k) + ")";
    o.log_x = log_x;
    o.log_y = true;
    o.width = 520;
    o.height = 340;
    std::ofstream(dir + "/" + file) << eocal::RenderSvgPlot(series, o) << "\n";
    md += "![" + o.title + "](" + file + ")\n\n";
  };
  md += "## Plots\n\n";
  plot("noise", "angle noise (arcsec)", true, 6, "accuracy_noise.svg");
  plot("targets", "number of targets", true, 6, "accuracy_targets.svg");
  plot("outliers", "gross outliers (%)", false, 6, "accuracy_outliers.svg");
  plot("outliers", "gross outliers (%)", false, 2, "accuracy_outliers_yaw.svg");
  std::ofstream(dir + "/accuracy.md") << md;
  std::fprintf(stderr, "wrote %s/accuracy.md\n", dir.c_str());
  return 0;
}
