// `eocal adjust`: several trackers and their targets in one network adjustment (docs/bundle.md).
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli.h"
#include "common_flags.h"
#include "eocal/calibrate_options.h"
#include "eocal/calibration_json.h"
#include "eocal/geodetic.h"
#include "eocal/network.h"
#include "eocal/network_csv.h"
#include "eocal/network_report.h"
#include "eocal/output_files.h"

DEFINE_string(targets, "",
              "adjust, calibrate: the targets CSV: id,e_m,n_m,u_m[,sigma_m or sigma_h_m,sigma_v_m] "
              "in the site frame (calibrate: the survey's local frame); empty coordinates for an "
              "unknown target (docs/bundle.md).");
DEFINE_string(trackers, "",
              "adjust: the trackers CSV: tracker,e_m,n_m,u_m[,azimuth,sigma_arcsec,sigma_range_m,"
              "terms] (nominal positions in the site frame; terms: the axis and range terms the "
              "tracker fits, e.g. \"CA NPAE RC\"; docs/bundle.md).");
DEFINE_string(site, "",
              "adjust: the site frame's origin LAT,LON,H (WGS84, ellipsoidal): positions may then "
              "be lat_deg,lon_deg,h_m, and each tracker's local frame is its own East-North-Up.");
DECLARE_string(output_dir);

namespace eocal_cli {

namespace {

// Makes `dir` and its missing parents; returns those it made, deepest first.
std::vector<std::filesystem::path> MakeDirectories(const std::string& dir) {
  std::vector<std::filesystem::path> missing;
  for (std::filesystem::path p = std::filesystem::absolute(dir).lexically_normal();
       !p.empty() && !std::filesystem::exists(p); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw eocal::Error(dir + ": cannot create the directory: " + error.message());
  return missing;
}

void PrintAdjustment(const eocal::Network& network, const eocal::NetworkResult& result) {
  std::fprintf(Messages(),
               "network: %zu trackers, %zu targets, %zu observations; %s after %d iterations\n"
               "variance factor %.4g (redundancy %d), global test (alpha %.2g): %s\n",
               network.trackers.size(), network.targets.size(), network.observations.size(),
               result.converged ? "converged" : "NOT converged", result.num_iterations,
               result.variance_factor, result.redundancy, result.global_test.alpha,
               result.global_test.accepted ? "accepted" : "rejected");
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    const eocal::NetworkTrackerResult& t = result.trackers[k];
    const eocal::EulerXyzDeg e = t.calibration.Euler();
    std::fprintf(Messages(),
                 "  %-8s roll %.7f pitch %.7f yaw %.7f deg, T (%.4f, %.4f, %.4f), d %.7f deg; "
                 "sky rms %.3f arcsec\n",
                 network.trackers[k].name.c_str(), e.roll_deg, e.pitch_deg, e.yaw_deg,
                 t.calibration.translation_in_gimbal.x(), t.calibration.translation_in_gimbal.y(),
                 t.calibration.translation_in_gimbal.z(), t.calibration.pitch_offset_deg,
                 t.sky_rms_arcsec);
    // Its terms, as calibrate prints them (value and sigma in the term's unit).
    for (const eocal::TermEstimate& term : t.terms) {
      const std::string unit = eocal::UnitText(eocal::InfoOfTerm(term.term), network.length_unit);
      std::fprintf(Messages(), "  %-8s %-5s %.5f +- %.3g %s\n", "", term.name(), term.value,
                   term.sigma.value.value_or(NAN), unit.c_str());
    }
  }
  std::fprintf(Messages(),
               "outliers: %d reading(s) (%d kept in the fit), %d mis-surveyed target(s); "
               "critical |w| %.3f (alpha %.3g over %d tests)%s\n",
               result.num_outliers, result.num_outliers_kept, result.num_mis_surveyed,
               result.w_test.critical_value, result.w_test.alpha, result.w_test.num_tests,
               result.tests_computed ? "" : "; the w-tests are not computed (--refit=false)");
  for (const std::string& w : result.warnings) std::fprintf(Messages(), "warning: %s\n", w.c_str());
  std::fprintf(Messages(),
               "wrote %s: targets.csv, readings.csv, network.json and one JSON per tracker\n",
               FLAGS_output_dir.c_str());
}

// The outputs checked, the adjustment, the outputs written and the summary printed; the exit
// status (4: not usable).
int WriteAdjustment(const eocal::Network& network, const eocal::NetworkOptions& options) {
  const std::string dir = FLAGS_output_dir + "/";
  eocal::OutputFiles outputs;
  outputs.AddInput("--observations", FLAGS_observations);
  outputs.AddInput("--targets", FLAGS_targets);
  outputs.AddInput("--trackers", FLAGS_trackers);
  outputs.AddOutput("targets.csv", dir + "targets.csv");
  outputs.AddOutput("network.json", dir + "network.json");
  outputs.AddOutput("readings.csv", dir + "readings.csv");
  for (const eocal::NetworkTracker& t : network.trackers)
    outputs.AddOutput(t.name + ".json", dir + t.name + ".json");
  if (!FLAGS_report.empty()) outputs.AddOutput("--report", FLAGS_report);
  outputs.Check();
  const eocal::NetworkResult result = eocal::AdjustNetwork(network, options);
  for (size_t k = 0; k < network.trackers.size(); ++k)
    outputs.Stage(
        network.trackers[k].name + ".json",
        eocal::FormatCalibrationJson(eocal::TrackerRecord(network, result, static_cast<int>(k))));
  outputs.Stage("targets.csv", eocal::FormatAdjustedTargetsCsv(network, result));
  outputs.Stage("network.json", eocal::FormatNetworkJson(network, result));
  outputs.Stage("readings.csv", eocal::FormatReadingResidualsCsv(network, result));
  if (!FLAGS_report.empty()) {
    eocal::NetworkReportOptions report;
    report.observations_path = FLAGS_observations;
    outputs.Stage("--report", eocal::RenderNetworkReport(network, result, report));
  }
  outputs.Commit();
  PrintAdjustment(network, result);
  return eocal::NetworkUnusableReasons(result).empty() ? 0 : 4;
}

}  // namespace

int RunAdjust() {
  for (const auto& [flag, value] : {std::pair{"observations", FLAGS_observations},
                                    {"targets", FLAGS_targets},
                                    {"trackers", FLAGS_trackers},
                                    {"output_dir", FLAGS_output_dir}})
    if (value.empty())
      throw UsageError(std::string("--") + flag + " is required",
                       "eocal adjust --observations=obs.csv --targets=targets.csv "
                       "--trackers=trackers.csv --output_dir=DIR");
  eocal::NetworkOptions options;
  if (!eocal::ParseLossType(FLAGS_loss, &options.loss))
    throw UsageError("invalid --loss '" + FLAGS_loss + "'",
                     "use none, huber, cauchy, soft_l1, arctan or tukey");
  // The outlier verdict's options, checked by calibrate's option table (one rule, one message).
  eocal::CalibrateOptions table;
  for (const char* name : {"w_test_alpha", "test_power", "refit"}) {
    std::string value;
    gflags::GetCommandLineOption(name, &value);
    try {
      eocal::SetCalibrateOption(name, value, std::string("--") + name, &table);
    } catch (const eocal::Error& e) {
      throw UsageError(e.message(), e.hint());
    }
  }
  if (options.loss == eocal::LossType::kNone && FlagGiven("refit"))
    throw UsageError(
        "--refit takes no effect with --loss=none (there are no outliers to refit "
        "without)",
        "drop --refit, or give a robust loss (--loss=cauchy)");
  options.w_test_alpha = table.refine.w_test_alpha;
  options.test_power = table.refine.test_power;
  options.refit_without_outliers = table.refine.refit_without_outliers;
  options.num_threads = ThreadsFromFlags();
  std::optional<eocal::GeodeticPosition> site;
  if (!FLAGS_site.empty()) site = eocal::ParseStation(FLAGS_site);
  const eocal::Network network =
      eocal::ReadNetwork(FLAGS_observations, FLAGS_targets, FLAGS_trackers, site);
  // The outputs are checked before the solve (an output over an input is found at once), in the
  // directory made for them; a failed run removes what it made (it changes no file).
  const std::vector<std::filesystem::path> made = MakeDirectories(FLAGS_output_dir);
  try {
    return WriteAdjustment(network, options);
  } catch (...) {
    for (const std::filesystem::path& d : made) {
      std::error_code ignored;
      std::filesystem::remove(d, ignored);  // only when empty
    }
    throw;
  }
}

extern const Command kAdjustCommand;
const Command kAdjustCommand = {
    "adjust",
    "adjust several trackers and their targets together (the network adjustment)",
    "  eocal adjust --observations=obs.csv --targets=targets.csv --trackers=trackers.csv\n"
    "      --output_dir=DIR [--loss=none]\n\n"
    "Each tracker's 7 parameters and every target (known: its survey prior; unknown: free) in\n"
    "one least-squares problem, the targets eliminated by the Schur complement. Under a robust\n"
    "loss the readings beyond Baarda's critical value (--w_test_alpha) are outliers, left out\n"
    "and the rest refitted (--refit); every reading and survey prior has its w-test, and a\n"
    "known target whose prior fails is named mis-surveyed. Writes DIR/TRACKER.json (the\n"
    "calibrate JSON: eocal apply reads it), DIR/targets.csv, DIR/readings.csv (each reading's\n"
    "residual, w-test and verdict) and DIR/network.json. Exits 4 when the result is not\n"
    "usable. `eocal simulate --num_trackers=3 --output_dir=DIR` makes a site to try.",
    {{"observations",
      "The readings: tracker,id,gimbal_az_deg,gimbal_el_deg[,gimbal_range_m,weight,face]. "
      "Required."},
     {"targets", "The targets CSV. Required."},
     {"trackers", "The trackers CSV. Required."},
     {"output_dir", "The directory for the results (created when missing). Required."},
     "site",
     {"report",
      "Also write the site report, one self-contained HTML file: the verdict, each tracker's "
      "parameters, a map of the trackers and targets with their error ellipses, the outliers, "
      "and each tracker's residual plots."},
     {"loss",
      "Robust loss on the readings and the survey priors: none, huber, cauchy (default), "
      "soft_l1, arctan, tukey; scale 3 sigmas."},
     {"refit",
      "With a robust loss: leave the outliers out and refit the rest by least squares (the "
      "covariance and the w-tests are the refit's; without it the w-tests are not computed)."},
     {"w_test_alpha",
      "Family-wise significance of the outlier verdict, over every reading's and survey "
      "prior's components (Baarda's w-test)."},
     {"test_power",
      "Power of the w-test for each reading's minimal detectable bias (readings.csv mdb_arcsec, "
      "mdb_range_m, bnr)."},
     "threads"},
    &RunAdjust};

}  // namespace eocal_cli
