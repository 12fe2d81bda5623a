// `eocal calibrate`: observations CSV -> calibration JSON.
#include <cstdio>
#include <string>

#include <gflags/gflags.h>

#include "cli.h"
#include "eocal/calibrate.h"
#include "eocal/calibration_json.h"
#include "eocal/csv_reader.h"
#include "eocal/geodetic.h"
#include "eocal/refine.h"

DEFINE_string(observations, "", "Observations CSV (docs/formats.md). Required.");
DEFINE_string(output, "",
              "Calibration JSON to write (atomically: a failed run leaves no file). Optional; "
              "without it the result is only printed.");
DEFINE_string(method, "ceres",
              "Estimator: ceres (joint refinement of rotation, translation and pitch offset, with "
              "uncertainty; docs/refinement.md), svd (closed form, eqs. 2-5, d = 0), paper (the "
              "paper's flow, steps 1-9).");
DEFINE_string(azimuth, "north_cw",
              "Azimuth convention of every azimuth in the file: north_cw (clockwise from North) "
              "or x_ccw (the paper's, counter-clockwise from +x).");
DEFINE_string(station, "",
              "Station WGS84 position LAT,LON,H (degrees, degrees, ellipsoidal metres); needed "
              "for geodetic references (ref_lat_deg, ref_lon_deg, ref_h_m).");
DEFINE_double(refraction_k, 0.0,
              "Terrestrial refraction coefficient k for geodetic references (0 = off; 0.13 is "
              "typical, about 10 arcsec at 5 km).");
DEFINE_double(paper_tolerance_deg, 1e-7,
              "Paper flow: stop when the azimuth and elevation RMS are both below this (deg).");
DEFINE_int32(paper_max_iterations, 10000, "Paper flow: iteration cap (passes).");
DEFINE_double(initial_pitch_offset_deg, 0.0, "Paper flow: pitch offset before the first pass (deg).");
DEFINE_bool(residuals, true, "Write per-observation residuals into the JSON.");
DEFINE_string(loss, "cauchy",
              "ceres: robust loss on the whitened residuals: none, huber, cauchy, soft_l1, arctan, "
              "tukey.");
DEFINE_double(loss_scale_arcsec, 0.0,
              "ceres: scale of the robust loss in arcsec (0 = 3 x --sigma_arcsec). The range "
              "residual uses the same scale in units of --sigma_range_m.");
DEFINE_double(sigma_arcsec, 5.0,
              "ceres: a priori standard deviation of a gimbal angle reading (arcsec). Sets the "
              "angle/range weighting; the covariance is scaled by the a posteriori variance factor.");
DEFINE_double(sigma_range_m, 0.5,
              "ceres: a priori standard deviation of a laser range (length unit of the survey, "
              "metres for real surveys).");
DEFINE_string(fix, "",
              "ceres: parameters held fixed at their initial values, comma-separated: rotation, "
              "translation, tx, ty, tz, pitch_offset.");
DEFINE_string(initial, "closed_form",
              "ceres: initial guess: closed_form (weighted closed form, iteratively reweighted "
              "with a robust loss), paper (closed form then the paper's flow), or a calibration "
              "JSON file whose values are the start (and the values of --fix'ed parameters).");
DEFINE_bool(use_ranges, true, "ceres: use the laser ranges when present (false: angles only).");
DEFINE_double(outlier_threshold, 4.0,
              "ceres: an observation whose largest whitened residual exceeds this many robust "
              "standard deviations (at least the a priori sigma) is an outlier.");
DEFINE_bool(refit, true,
              "ceres: with a robust loss, solve again without the outliers (plain least squares); "
              "the estimate and sigmas are then those of the inliers.");
DEFINE_int32(max_iterations, 100, "ceres: iteration limit of each solve.");
DEFINE_int32(threads, 1, "ceres: threads for the solver and the covariance.");

namespace eocal_cli {

eocal::ObservationSet ReadObservationsFromFlags() {
  if (FLAGS_observations.empty())
    throw eocal::Error("--observations is required", "give the observations CSV: --observations=FILE.csv");
  eocal::CsvReadOptions read;
  if (!eocal::ParseAzimuthConvention(FLAGS_azimuth, &read.convention))
    throw eocal::Error("invalid --azimuth '" + FLAGS_azimuth + "'", "use --azimuth=north_cw or --azimuth=x_ccw");
  if (!FLAGS_station.empty()) read.station = eocal::ParseStation(FLAGS_station);
  read.refraction_k = FLAGS_refraction_k;
  eocal::CsvReadSummary summary;
  eocal::ObservationSet set = eocal::ReadObservationsCsv(FLAGS_observations, read, &summary);
  for (const std::string& w : summary.warnings) std::fprintf(stderr, "eocal: warning: %s\n", w.c_str());
  return set;
}

void PrintRecord(const eocal::CalibrationRecord& r) {
  const eocal::EulerXyzDeg e = r.calibration.Euler();
  const Eigen::Vector3d& t = r.calibration.translation_in_gimbal;
  auto sig = [&](int k) -> std::string {
    if (!r.has_sigma) return "";
    if (!r.sigma[k].value) return "  (not determined)";
    char buf[64];
    std::snprintf(buf, sizeof(buf), "  +- %.3g", *r.sigma[k].value);
    return buf;
  };
  std::printf("method        %s (%d observations, azimuth %s)\n", r.method.c_str(),
              r.num_observations, eocal::AzimuthConventionName(r.calibration.convention));
  std::printf("roll          %14.7f deg%s\n", e.roll_deg, sig(eocal::kRoll).c_str());
  std::printf("pitch         %14.7f deg%s\n", e.pitch_deg, sig(eocal::kPitch).c_str());
  std::printf("yaw           %14.7f deg%s\n", e.yaw_deg, sig(eocal::kYaw).c_str());
  std::printf("tx            %14.7f%s\n", t.x(), sig(eocal::kTx).c_str());
  std::printf("ty            %14.7f%s\n", t.y(), sig(eocal::kTy).c_str());
  std::printf("tz            %14.7f%s\n", t.z(), sig(eocal::kTz).c_str());
  std::printf("pitch_offset  %14.7f deg%s\n", r.calibration.pitch_offset_deg,
              sig(eocal::kPitchOffset).c_str());
  const eocal::EulerXyzDeg ie = r.calibration.InverseEuler();
  std::printf("inverse (R^T) roll %.7f, pitch %.7f, yaw %.7f deg\n", ie.roll_deg, ie.pitch_deg,
              ie.yaw_deg);
  std::printf("rms az %.3e deg, rms el %.3e deg, sky rms %.3f arcsec\n", r.rms_az_deg,
              r.rms_el_deg, r.sky_rms_arcsec);
}

eocal::RefineOptions RefineOptionsFromFlags() {
  eocal::RefineOptions ro;
  if (!eocal::ParseLossType(FLAGS_loss, &ro.loss))
    throw eocal::Error("invalid --loss '" + FLAGS_loss + "'",
                       "use none, huber, cauchy, soft_l1, arctan or tukey");
  ro.loss_scale_arcsec = FLAGS_loss_scale_arcsec;
  ro.sigma_arcsec = FLAGS_sigma_arcsec;
  ro.sigma_range = FLAGS_sigma_range_m;
  ro.use_ranges = FLAGS_use_ranges;
  ro.outlier_threshold = FLAGS_outlier_threshold;
  ro.refit_without_outliers = FLAGS_refit;
  ro.max_iterations = FLAGS_max_iterations;
  ro.num_threads = FLAGS_threads;
  std::string error;
  if (!ro.fixed.Parse(FLAGS_fix, &error)) throw eocal::Error("invalid --fix: " + error);
  if (FLAGS_initial == "closed_form") {
    ro.initial_guess = eocal::InitialGuess::kClosedForm;
  } else if (FLAGS_initial == "paper") {
    ro.initial_guess = eocal::InitialGuess::kClosedFormThenPaper;
    ro.paper_flow.tolerance_deg = FLAGS_paper_tolerance_deg;
    ro.paper_flow.max_iterations = FLAGS_paper_max_iterations;
  } else {
    ro.initial_guess = eocal::InitialGuess::kGiven;
    ro.initial_calibration = eocal::ReadCalibrationJson(FLAGS_initial).calibration;
  }
  if (!ro.IsValid(&error)) throw eocal::Error("invalid refinement flags: " + error);
  return ro;
}

int RunCalibrate() {
  eocal::CalibrateOptions options;
  if (!eocal::ParseMethod(FLAGS_method, &options.method))
    throw eocal::Error("invalid --method '" + FLAGS_method + "'", "use --method=svd or --method=paper");
  options.paper_flow.tolerance_deg = FLAGS_paper_tolerance_deg;
  options.paper_flow.max_iterations = FLAGS_paper_max_iterations;
  options.paper_flow.initial_pitch_offset_deg = FLAGS_initial_pitch_offset_deg;
  options.include_residuals = FLAGS_residuals;
  std::string error;
  if (!options.paper_flow.IsValid(&error)) throw eocal::Error("invalid paper-flow flags: " + error);
  options.refine = RefineOptionsFromFlags();

  const eocal::ObservationSet set = ReadObservationsFromFlags();
  eocal::CalibrationRecord record;
  eocal::CalibrateSummary summary;
  eocal::Calibrate(options, set, &record, &summary);
  PrintRecord(record);
  std::printf("%s\n", summary.full.empty() ? summary.brief.c_str() : summary.full.c_str());
  std::fflush(stdout);
  if (!summary.usable) std::fprintf(stderr, "eocal: warning: %s\n", summary.brief.c_str());
  if (!FLAGS_output.empty()) {
    eocal::WriteCalibrationJson(FLAGS_output, record);
    std::printf("wrote %s\n", FLAGS_output.c_str());
  }
  return 0;
}

const Command kCalibrateCommand = {
    "calibrate",
    "fit the 7 calibration parameters to an observations CSV and write the calibration JSON",
    "  eocal calibrate --observations=FILE.csv [--method=ceres|svd|paper]\n"
    "                  [--azimuth=north_cw|x_ccw] [--station=LAT,LON,H] [--output=CALIBRATION.json]\n"
    "                  [--loss=cauchy] [--sigma_arcsec=5] [--sigma_range_m=0.5] [--fix=...]\n\n"
    "Example (the paper's example, which uses the x_ccw convention):\n"
    "  eocal calibrate --observations=tests/data/paper_example.csv --azimuth=x_ccw \\\n"
    "                  --method=paper --output=cal.json\n"
    "Example (a survey in metres, robust joint refinement):\n"
    "  eocal calibrate --observations=survey.csv --sigma_arcsec=5 --sigma_range_m=0.3 \\\n"
    "                  --loss=cauchy --output=cal.json",
    {"observations", "output", "method", "azimuth", "station", "refraction_k",
     "paper_tolerance_deg", "paper_max_iterations", "initial_pitch_offset_deg", "residuals", "loss",
     "loss_scale_arcsec", "sigma_arcsec", "sigma_range_m", "fix", "initial", "use_ranges",
     "outlier_threshold", "refit", "max_iterations", "threads"},
    &RunCalibrate};

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {kCalibrateCommand};
  return commands;
}

}  // namespace eocal_cli
