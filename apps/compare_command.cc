// `eocal compare`: svd, paper and ceres side by side on the same observations.
#include <gflags/gflags.h>

#include <cstdio>

#include "cli.h"
#include "common_flags.h"
#include "eocal/calibration_json.h"
#include "eocal/compare.h"
#include "eocal/output_files.h"

DECLARE_string(truth);

namespace eocal_cli {

int RunCompare() {
  eocal::CalibrateOptions options = CalibrateOptionsFromFlags(false);
  eocal::OutputFiles outputs;
  AddInputFlags(&outputs);
  outputs.AddInput("--truth", FLAGS_truth);
  outputs.AddOutput("--output", FLAGS_output);
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  const eocal::ObservationSet set = ReadObservationsFromFlags();
  Progress progress("paper flow");
  const int cap = options.refine.paper_flow.max_iterations;
  options.refine.paper_flow.progress = [&](int pass) { progress.Update(double(pass) / cap); };
  std::optional<eocal::Calibration> truth;
  if (!FLAGS_truth.empty()) {
    truth = eocal::ReadCalibrationJson(FLAGS_truth).calibration;
    if (truth->convention != set.convention)
      throw eocal::Error(
          FLAGS_truth + ": its azimuth convention differs from --azimuth",
          "give --azimuth=" + std::string(eocal::AzimuthConventionName(truth->convention)));
  }
  const std::vector<eocal::MethodComparison> rows = eocal::CompareMethods(options, set, truth);
  progress.Done();
  if (!FLAGS_output.empty()) {
    outputs.Stage("--output", eocal::FormatComparisonJson(rows, set, truth.has_value()));
    outputs.Commit();
  }
  std::fprintf(
      Messages(),
      "%d observations from %s (azimuth %s); ceres: loss %s, sigma %.3g arcsec, range sigma "
      "%.3g %s\n\n",
      set.size(), FLAGS_observations.c_str(), eocal::AzimuthConventionName(set.convention),
      FLAGS_loss.c_str(), FLAGS_sigma_arcsec, FLAGS_sigma_range_m, set.length_unit.c_str());
  std::fprintf(Messages(), "%s", eocal::FormatComparison(rows, truth.has_value()).c_str());
  // Why a method's calibration is not usable, before the details.
  for (const eocal::MethodComparison& r : rows)
    for (const std::string& reason : r.record.unusable_reasons)
      std::fprintf(Messages(), "%s not usable: %s\n", r.record.method.c_str(), reason.c_str());
  for (const eocal::MethodComparison& r : rows)
    std::fprintf(
        Messages(), "\n%s: %s", r.record.method.c_str(),
        r.summary.full.empty() ? (r.summary.brief + "\n").c_str() : r.summary.full.c_str());
  if (!FLAGS_output.empty()) std::fprintf(Messages(), "\nwrote %s\n", FLAGS_output.c_str());
  return 0;
}

extern const Command kCompareCommand;
const Command kCompareCommand = {
    "compare",
    "run svd, paper and ceres on the same observations and print them side by side",
    "  eocal compare --observations=FILE.csv [--truth=TRUTH.json] [--azimuth=...] [ceres flags]\n\n"
    "The table shows the 7 parameters, the RMS, the least-squares cost over all observations, the\n"
    "time and, with --truth (a calibration JSON, e.g. from `eocal simulate --truth_output`), each\n"
    "method's error against the truth.",
    {{"observations", "Observations: a CSV (docs/formats.md) or a TPOINT INDAT file. Required."},
     {"output",
      "Also write the comparison as JSON (every method's parameters, sigmas, RMS, cost, time and "
      "error against --truth; docs/formats.md)."},
     {"truth",
      "A calibration JSON with the true values (e.g. from `eocal simulate --truth_output`): adds "
      "each method's error against it."},
     "azimuth",
     "station",
     "refraction_k",
     "paper_tolerance_deg",
     "paper_max_iterations",
     "loss",
     "loss_scale_arcsec",
     "sigma_arcsec",
     "sigma_range_m",
     "fix",
     "use_ranges",
     "outlier_threshold",
     "refit",
     "threads",
     "max_input_mb",
     "length_unit",
     "format",
     "tpoint_south_zero",
     "terms",
     "exclude",
     {"v",
      "Verbosity of the diagnostics on stderr: 0 (default) warnings and errors only, 1 phases and "
      "timings."}},
    &RunCompare};

}  // namespace eocal_cli
