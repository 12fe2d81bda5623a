// `eocal apply`: localisation and guidance with a calibration, CSV in, CSV out.
#include <gflags/gflags.h>

#include <cstdio>

#include "cli.h"
#include "common_flags.h"
#include "eocal/apply.h"
#include "eocal/calibration_json.h"
#include "eocal/csv_reader.h"
#include "eocal/geodetic.h"
#include "eocal/network_csv.h"
#include "eocal/output_files.h"
#include "eocal/tpoint.h"

DEFINE_string(calibration, "",
              "apply: the calibration JSON written by `eocal calibrate`. Required.");
DEFINE_string(
    input, "",
    "apply: the input CSV (gimbal readings to locate, or targets to point at). Required.");
DEFINE_string(network, "",
              "apply: a network.json of `eocal adjust`: locate each target of --input (tracker, "
              "id, gimbal_az_deg, gimbal_el_deg[, gimbal_range_m]) from the readings of every "
              "tracker that sees it (docs/bundle.md). Instead of --calibration.");
DEFINE_string(mode, "auto",
              "apply: locate (gimbal az, el, laser range -> target position), point (target -> "
              "gimbal command) or auto (locate when the input has gimbal_az_deg).");

namespace eocal_cli {

// --network: each target of the input intersected from its readings.
int RunApplyNetwork() {
  if (!FLAGS_calibration.empty())
    throw UsageError("--network and --calibration are both given",
                     "give one: --network locates from several trackers' readings");
  // (The network's files are read whole, without --max_input_mb's bound.)
  for (const char* flag : {"mode", "station", "allow_unusable", "max_input_mb"})
    if (FlagGiven(flag))
      throw UsageError("--" + std::string(flag) + " has no effect with --network",
                       "a network locates (site frame, its trackers' calibrations)");
  eocal::OutputFiles outputs;
  outputs.AddInput("--network", FLAGS_network);
  outputs.AddInput("--input", FLAGS_input);
  outputs.AddOutput("--output", FLAGS_output.empty() ? "-" : FLAGS_output);
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  const eocal::NetworkCalibration network = eocal::ReadNetworkCalibration(FLAGS_network);
  outputs.Stage("--output", eocal::IntersectReadingsCsv(network, FLAGS_input));
  outputs.Commit();
  if (!FLAGS_output.empty())
    std::fprintf(Messages(), "wrote %s: the targets located by the network's trackers\n",
                 FLAGS_output.c_str());
  return 0;
}

int RunApply() {
  if (FLAGS_input.empty())
    throw UsageError("--input is required", "give the input CSV: --input=targets.csv");
  if (!FLAGS_network.empty()) return RunApplyNetwork();
  if (FLAGS_calibration.empty())
    throw UsageError("--calibration is required",
                     "give the calibration JSON: --calibration=cal.json");
  eocal::ApplyOptions options;
  if (FLAGS_mode == "locate") {
    options.mode = eocal::ApplyMode::kLocate;
  } else if (FLAGS_mode == "point") {
    options.mode = eocal::ApplyMode::kPoint;
  } else if (FLAGS_mode != "auto") {
    throw UsageError("invalid --mode '" + FLAGS_mode + "'", "use --mode=locate, point or auto");
  }
  if (!FLAGS_station.empty()) options.station = eocal::ParseStation(FLAGS_station);
  // Without --output the CSV goes to standard output (a failed write is an error).
  eocal::OutputFiles outputs;
  outputs.AddInput("--calibration", FLAGS_calibration);
  outputs.AddInput("--input", FLAGS_input);
  outputs.AddOutput("--output", FLAGS_output.empty() ? "-" : FLAGS_output);
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  const size_t max_bytes = MaxInputBytesFromFlags();
  // A calibration JSON, or a TPOINT-style term list (`eocal calibrate --tpoint_output`).
  const eocal::CalibrationFile calibration =
      eocal::ReadCalibrationFile(FLAGS_calibration, max_bytes);
  if (!calibration.record.usable && !FLAGS_allow_unusable) {
    std::string reasons;
    for (const std::string& r : calibration.record.unusable_reasons) reasons += "; " + r;
    throw eocal::Error(FLAGS_calibration + ": the calibration is marked not usable" + reasons,
                       "calibrate again (the reasons say how), or give --allow_unusable to use it "
                       "as it is");
  }
  options.south_zero_azimuth = calibration.south_zero_azimuth;
  eocal::ApplySummary summary;
  const std::string out = eocal::ApplyCalibrationToCsvFile(calibration.record, FLAGS_input,
                                                           max_bytes, options, &summary);
  outputs.Stage("--output", out);
  outputs.Commit();
  if (!FLAGS_output.empty()) {
    std::fprintf(Messages(), "wrote %s: %d row(s), %s%s\n", FLAGS_output.c_str(), summary.num_rows,
                 summary.mode == eocal::ApplyMode::kLocate ? "localisation" : "guidance",
                 summary.has_uncertainty ? ", with one-sigma from the calibration's covariance"
                                         : " (the calibration has no covariance: no sigmas)");
  }
  return 0;
}

extern const Command kApplyCommand;
const Command kApplyCommand = {
    "apply",
    "locate targets from gimbal readings, or point the gimbal at targets, with a calibration",
    "  eocal apply --calibration=cal.json --input=IN.csv [--output=OUT.csv] [--mode=auto]\n"
    "              [--station=LAT,LON,H]\n\n"
    "Localisation input columns: id, gimbal_az_deg, gimbal_el_deg, gimbal_range_m; output: id,\n"
    "east_m, north_m, up_m, [lat_deg, lon_deg, h_m with --station], sigma_east_m, sigma_north_m,\n"
    "sigma_up_m. Guidance input: id and target_east_m, target_north_m, target_up_m, or\n"
    "target_lat_deg, target_lon_deg, target_h_m (WGS84, with --station); output: id, "
    "gimbal_az_deg,\n"
    "gimbal_el_deg, gimbal_range_m, sigma_az_arcsec, sigma_el_arcsec, sigma_range_m. The sigmas\n"
    "are the calibration's contribution (its covariance), not the reading noise. Angles use the\n"
    "calibration's azimuth convention. Without --output the CSV goes to standard output.\n\n"
    "  eocal apply --network=DIR/network.json --input=READINGS.csv [--output=OUT.csv]\n\n"
    "locates each target (id) of the readings (tracker, id, gimbal_az_deg, gimbal_el_deg,\n"
    "gimbal_range_m) from every tracker that read it: e_m, n_m, u_m in the site frame with the\n"
    "covariance of the readings' noise and of the trackers' calibrations (docs/bundle.md).",
    {{"calibration", "The calibration JSON written by `eocal calibrate`. Required, or --network."},
     "input",
     "network",
     {"output",
      "The results CSV (docs/formats.md, \"eocal apply\"); without it the CSV goes to standard "
      "output."},
     "mode",
     {"station",
      "Station WGS84 position LAT,LON,H: adds WGS84 columns to localisation, and is needed for "
      "WGS84 targets in guidance."},
     "max_input_mb",
     {"allow_unusable",
      "Use a calibration marked not usable (\"usable\": false; `eocal calibrate` exit status "
      "4)."},
     {"v",
      "Verbosity of the diagnostics on stderr: 0 (default) warnings and errors only, 1 phases and "
      "timings."}},
    &RunApply};

}  // namespace eocal_cli
