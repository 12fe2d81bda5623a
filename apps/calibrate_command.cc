// `eocal calibrate`: observations CSV -> calibration JSON.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <string>

#include "cli.h"
#include "common_flags.h"
#include "eocal/calibrate.h"
#include "eocal/calibration_json.h"
#include "eocal/network_csv.h"
#include "eocal/output_files.h"
#include "eocal/paper_flow.h"
#include "eocal/report.h"
#include "eocal/shared_targets.h"
#include "eocal/tpoint.h"

DEFINE_string(
    report, "",
    "calibrate: also write a self-contained HTML report (parameters, statistics, residual "
    "and sky plots, convergence of the paper's flow beside the refinement).");

DEFINE_string(residuals_output, "",
              "Write the per-observation residuals as CSV (id, az_deg, el_deg, range, outlier, "
              "masked) to this file instead of into the JSON.");
DEFINE_int32(residuals_table, 0,
             "Print the N largest residuals (on the sky, arcsec) with their ids, then every "
             "outlier and masked observation (0: none).");

DEFINE_string(tpoint_output, "",
              "calibrate: also write the fit as a TPOINT-style term list (IA IE AN AW and the axis "
              "terms, value and sigma in arcsec, sky RMS); `eocal apply` reads it back.");

DEFINE_string(targets_output, "",
              "calibrate --targets: also write the adjusted targets CSV (as `eocal adjust`'s "
              "targets.csv: position, sigmas, shift from the survey, w-test, mis_surveyed).");
DECLARE_string(targets);

namespace eocal_cli {

// The exit status of a run that wrote `record`: 0, or kExitUnusable (not usable, without
// --allow_unusable), said on stderr with its reasons.
int UnusableExit(const eocal::CalibrationRecord& record) {
  if (record.usable) return 0;
  std::fprintf(stderr, "eocal: %s: the calibration is not usable:\n",
               FLAGS_allow_unusable ? "warning" : "error");
  for (const std::string& reason : record.unusable_reasons)
    std::fprintf(stderr, "  - %s\n", reason.c_str());
  if (FLAGS_allow_unusable) return 0;
  std::fprintf(stderr,
               "  hint: the outputs are written (\"usable\": false) for inspection; `eocal "
               "apply` refuses them. --allow_unusable exits 0 (exit status %d)\n",
               kExitUnusable);
  return kExitUnusable;
}

// The verdict first: usable, or not and why, with the pointing error to expect.
void PrintVerdict(const eocal::CalibrationRecord& r) {
  std::string pointing;
  if (std::isfinite(r.predicted_pointing_arcsec)) {
    char text[240];
    std::snprintf(text, sizeof(text), " (predicted pointing error %.3g arcsec RMS, %s)",
                  r.predicted_pointing_arcsec, eocal::PredictedPointingSourceText(r).c_str());
    pointing = text;
  }
  if (r.usable) {
    std::fprintf(Messages(), "verdict       usable%s\n", pointing.c_str());
    return;
  }
  std::fprintf(Messages(), "verdict       NOT USABLE%s\n", pointing.c_str());
  for (const std::string& reason : r.unusable_reasons)
    std::fprintf(Messages(), "  - %s\n", reason.c_str());
}

void PrintRecord(const eocal::CalibrationRecord& r) {
  const eocal::EulerXyzDeg e = r.calibration.Euler();
  const Eigen::Vector3d& t = r.calibration.translation_in_gimbal;
  // Sigmas of angles in arcsec (as in the report), of lengths in the length unit.
  auto sig = [&](int k, double unit, const char* unit_name) -> std::string {
    if (!r.has_sigma) return "";
    if (!r.sigma[k].value) return "  (not determined)";
    char buf[64];
    std::snprintf(buf, sizeof(buf), "  +- %.3g %s", *r.sigma[k].value * unit, unit_name);
    return buf;
  };
  const char* len = r.length_unit.c_str();
  std::fprintf(Messages(), "method        %s (%d observations, azimuth %s%s)\n", r.method.c_str(),
               r.num_observations, eocal::AzimuthConventionName(r.calibration.convention),
               FLAGS_tpoint_south_zero ? ", read from TPOINT's S=0" : "");
  std::fprintf(Messages(), "roll          %14.7f deg%s\n", e.roll_deg,
               sig(eocal::kRoll, 3600, "arcsec").c_str());
  std::fprintf(Messages(), "pitch         %14.7f deg%s\n", e.pitch_deg,
               sig(eocal::kPitch, 3600, "arcsec").c_str());
  std::fprintf(Messages(), "yaw           %14.7f deg%s\n", e.yaw_deg,
               sig(eocal::kYaw, 3600, "arcsec").c_str());
  std::fprintf(Messages(), "tx            %14.7f %s%s\n", t.x(), len,
               sig(eocal::kTx, 1, len).c_str());
  std::fprintf(Messages(), "ty            %14.7f %s%s\n", t.y(), len,
               sig(eocal::kTy, 1, len).c_str());
  std::fprintf(Messages(), "tz            %14.7f %s%s\n", t.z(), len,
               sig(eocal::kTz, 1, len).c_str());
  std::fprintf(Messages(), "pitch_offset  %14.7f deg%s\n", r.calibration.pitch_offset_deg,
               sig(eocal::kPitchOffset, 3600, "arcsec").c_str());
  // A run read in S=0 shows its terms as TPOINT does (PrintTpointTerms), not in north_cw.
  for (const eocal::TermEstimate& term :
       FLAGS_tpoint_south_zero ? std::vector<eocal::TermEstimate>() : r.terms) {
    char sigma[64] = "  (not determined)";
    const std::string unit = eocal::UnitText(eocal::InfoOfTerm(term.term), r.length_unit);
    if (term.sigma.value)
      std::snprintf(sigma, sizeof(sigma), "  +- %.3g %s", *term.sigma.value, unit.c_str());
    std::fprintf(Messages(), "%-13s %14.5f %s%s\n", term.name(), term.value, unit.c_str(), sigma);
  }
  const eocal::EulerXyzDeg ie = r.calibration.InverseEuler();
  std::fprintf(Messages(), "inverse (R^T) roll %.7f, pitch %.7f, yaw %.7f deg\n", ie.roll_deg,
               ie.pitch_deg, ie.yaw_deg);
  std::fprintf(Messages(), "rms az %.3f arcsec, rms el %.3f arcsec, sky rms %.3f arcsec\n",
               r.rms_az_deg * 3600, r.rms_el_deg * 3600, r.sky_rms_arcsec);
}

// What the S=0 display says of its sigmas.
std::string TpointSigmaNote(const eocal::CalibrationRecord& record) {
  char note[240];
  std::snprintf(note, sizeof(note),
                "in TPOINT's S=0 azimuth convention and names, as --tpoint_output writes them; "
                "sigma: TPOINT's, eocal's x sqrt(redundancy / N) = x %.4g",
                eocal::TpointSigmaFactor(record));
  return note;
}

// A star run read with --tpoint_south_zero: the model as TPOINT names and signs it.
void PrintTpointTerms(const eocal::CalibrationRecord& record) {
  const eocal::TpointTermList list = eocal::TermListOfRecord(record, "", true);
  std::fprintf(Messages(), "TPOINT terms (%s):\n", TpointSigmaNote(record).c_str());
  for (const auto& [name, vs] : list.terms)
    std::fprintf(Messages(), "  %-6s %+12.4f arcsec  +- %.4f\n", name.c_str(), vs.first, vs.second);
}

// The TPOINT-style term list, in the azimuth convention of the input (S=0 with
// --tpoint_south_zero) and with TPOINT's sigmas.
std::string TermListOf(const eocal::CalibrationRecord& record) {
  // A TPOINT run's list carries its caption, as TPOINT's own lists do.
  std::string caption = TpointCaptionOfObservations().empty()
                            ? "eocal " + record.method + " fit of " + FLAGS_observations
                            : TpointCaptionOfObservations();
  if (eocal::FindTermEstimate(record.terms, eocal::kTermRC) ||
      eocal::FindTermEstimate(record.terms, eocal::kTermRS))
    caption += " (RC in the survey's length unit and RS in ppm are eocal's range terms)";
  // A TPOINT model has no sensor offset: the list says it leaves the fitted one out.
  const Eigen::Vector3d& t = record.calibration.translation_in_gimbal;
  if (t.norm() > 0.0) {
    char offset[160];
    std::snprintf(offset, sizeof(offset), "T = (%.6g, %.6g, %.6g)", t.x(), t.y(), t.z());
    caption += std::string(" (without the sensor offset ") + offset +
               " in the survey's length unit: a TPOINT model has none)";
    std::fprintf(stderr,
                 "eocal: warning: the term list (--tpoint_output) leaves out the sensor offset %s: "
                 "`eocal apply` of it locates and points at targets at a finite range without it "
                 "(apply the calibration JSON for those)\n",
                 offset);
  }
  return eocal::FormatTpointTermList(
      eocal::TermListOfRecord(record, caption, FLAGS_tpoint_south_zero));
}

// The report's date, now.
std::string ReportDateNow() {
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  return date;
}

// The HTML report, with the paper's flow on the same data for the convergence plot
// (eocal::PaperFlowForReport: at most 300 passes, on a sample of a large set).
std::string ReportOf(const eocal::CalibrateOptions& options, const eocal::ObservationSet& set,
                     const eocal::CalibrationRecord& record) {
  eocal::ReportOptions ro;
  std::vector<eocal::PaperFlowPass> passes = record.iterations;
  ro.paper_flow_diverged = record.paper_flow && record.paper_flow->diverged;
  if (passes.empty())
    passes = eocal::PaperFlowForReport(options.refine.paper_flow, set, &ro.paper_flow_diverged,
                                       &ro.paper_flow_note);
  ro.observations_path = FLAGS_observations;
  if (FLAGS_tpoint_south_zero) {
    for (const auto& [name, vs] : eocal::TermListOfRecord(record, "", true).terms)
      ro.tpoint_terms.push_back({name, vs.first, vs.second});
    ro.tpoint_note = "The model " + TpointSigmaNote(record) + ".";
  }
  ro.created = ReportDateNow();
  return eocal::RenderHtmlReport(record, set, passes, ro);
}

// The N largest residuals on the sky, then the outliers and masked observations, in arcsec.
void PrintResidualsTable(const eocal::CalibrationRecord& r, const eocal::ObservationSet& set,
                         int n) {
  if (n <= 0 || r.residuals.size() != set.observations.size()) return;
  std::vector<std::pair<double, int>> sky;  // (on-sky residual arcsec, index)
  for (size_t i = 0; i < r.residuals.size(); ++i) {
    const double el =
        eocal::AzElFromVector(set.observations[i].target_in_local, r.calibration.convention).el_deg;
    const double da = r.residuals[i].az_deg * std::cos(eocal::DegToRad(el)) * 3600;
    sky.emplace_back(std::hypot(da, r.residuals[i].el_deg * 3600), static_cast<int>(i));
  }
  std::vector<std::pair<double, int>> sorted = sky;
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  // A star run (no laser range) has no range column.
  const bool ranges = set.AnyHasGimbalRange();
  auto row = [&](int i) {
    const eocal::ObservationResidual& o = r.residuals[i];
    char range[32] = "";
    if (ranges) std::snprintf(range, sizeof(range), " %12.4f", o.range);
    std::fprintf(Messages(), "  %-16s %12.3f %12.3f %12.3f%s  %s\n", std::string(set.id(i)).c_str(),
                 sky[i].first, o.az_deg * 3600, o.el_deg * 3600, range,
                 o.masked    ? "masked"
                 : o.outlier ? "outlier"
                             : "");
  };
  std::fprintf(Messages(),
               "largest residuals (arcsec%s; az is reference minus model azimuth, not x cos E):\n"
               "  %-16s %12s %12s %12s%s\n",
               (ranges ? ", range in " + r.length_unit : std::string()).c_str(), "id", "sky", "az",
               "el", ranges ? "        range" : "");
  for (int k = 0; k < std::min<int>(n, sorted.size()); ++k) row(sorted[k].second);
  int flagged = 0;
  for (size_t i = 0; i < r.residuals.size(); ++i)
    flagged += r.residuals[i].outlier || r.residuals[i].masked;
  if (flagged == 0) return;
  std::fprintf(Messages(), "outliers and masked observations (%d):\n", flagged);
  for (size_t i = 0; i < r.residuals.size(); ++i)
    if (r.residuals[i].outlier || r.residuals[i].masked) row(static_cast<int>(i));
}

void PrintTermSelection(const eocal::TermSelection& ts) {
  std::fprintf(Messages(),
               "term selection (candidates %s; %d observations, least squares): selected %s\n",
               eocal::SelectedTermsText(ts.candidates).c_str(), ts.num_observations,
               eocal::SelectedTermsText(ts.selected).c_str());
  for (const eocal::TermSelectionStep& step : ts.path)
    std::fprintf(Messages(), "  %-8s %-5s BIC %10.1f  sky RMS %8.3f arcsec  %s\n",
                 eocal::TermSelectionActionName(step.action),
                 step.term >= 0 ? eocal::TermName(step.term) : "", step.bic, step.sky_rms_arcsec,
                 step.reason.c_str());
}

void PrintCrossValidation(const eocal::CrossValidationResult& cv) {
  std::fprintf(
      Messages(),
      "cross-validation (%d folds over %d targets, %d predicted%s): pointing error at "
      "directions not in the fit, arcsec on the sky\n"
      "               %10s %10s %10s\n",
      cv.folds, cv.num_groups, cv.num_predicted,
      cv.failed_folds ? (", " + std::to_string(cv.failed_folds) + " folds failed").c_str() : "",
      "azimuth", "elevation", "total");
  std::fprintf(Messages(),
               "  predicted RMS %10.3f %10.3f %10.3f\n  predicted p95 %10.3f %10.3f %10.3f\n",
               cv.azimuth.rms_arcsec, cv.elevation.rms_arcsec, cv.total.rms_arcsec,
               cv.azimuth.p95_arcsec, cv.elevation.p95_arcsec, cv.total.p95_arcsec);
  std::fprintf(Messages(),
               "  fit RMS       %10.3f %10.3f %10.3f   (the same observations, seen by the fit)\n",
               cv.fit_azimuth.rms_arcsec, cv.fit_elevation.rms_arcsec, cv.fit_total.rms_arcsec);
  std::fprintf(Messages(),
               "  covariance    %10.3f %10.3f              (reading noise and calibration "
               "uncertainty)\n",
               cv.predicted_azimuth_arcsec, cv.predicted_elevation_arcsec);
}

// The calibration JSON (--output) and the residuals CSV (--residuals_output), streamed; with
// --residuals_output (or --residuals=false) the JSON has no residuals.
void StageRecord(const eocal::CalibrationRecord& record, eocal::OutputFiles* outputs) {
  const bool residuals_in_json = FLAGS_residuals && FLAGS_residuals_output.empty();
  if (!FLAGS_output.empty())
    outputs->StageStream("--output", [&](const eocal::OutputFiles::Writer& write) {
      eocal::StreamCalibrationJson(record, write, residuals_in_json, ThreadsFromFlags());
    });
  if (!FLAGS_residuals_output.empty())
    outputs->StageStream("--residuals_output", [&](const eocal::OutputFiles::Writer& write) {
      eocal::StreamResidualsCsv(record, write, ThreadsFromFlags());
    });
}

// --targets: every flag given takes effect with a targets file, or is a usage error.
void CheckFlagsTakeEffectWithTargets(const eocal::CalibrateOptions& options) {
  if (const std::optional<eocal::InertOption> inert =
          eocal::FindOptionInertWithTargets(options, GivenOptionFlags()))
    throw UsageError(
        "--" + inert->name + " has no effect with --targets: " + SpelledAsFlags(inert->reason),
        SpelledAsFlags(inert->hint));
  for (const char* flag : {"tpoint_output", "format", "tpoint_south_zero", "refraction_k",
                           "exclude", "length_unit", "max_input_mb", "progress"})
    if (FlagGiven(flag))
      throw UsageError(std::string("--") + flag +
                           " has no effect with --targets (the readings and the targets are "
                           "CSVs in metres, adjusted together)",
                       std::string("drop --") + flag +
                           ", or give the references in the observations without --targets");
}

void PrintTargetsVerdict(const eocal::NetworkResult& result) {
  std::fprintf(Messages(),
               "adjusted with its %zu targets: %s after %d iterations, variance factor %.4g "
               "(redundancy %d), global test (alpha %.2g): %s\n",
               result.targets.size(), result.converged ? "converged" : "NOT converged",
               result.num_iterations, result.variance_factor, result.redundancy,
               result.global_test.alpha, result.global_test.accepted ? "accepted" : "rejected");
  std::fprintf(Messages(),
               "%d mis-surveyed target(s); outliers: %d reading(s) (%d kept in the fit); "
               "critical |w| %.3f (alpha %.3g over %d tests)\n",
               result.num_mis_surveyed, result.num_outliers, result.num_outliers_kept,
               result.w_test.critical_value, result.w_test.alpha, result.w_test.num_tests);
  for (const std::string& w : result.warnings) std::fprintf(Messages(), "warning: %s\n", w.c_str());
}

// `eocal calibrate --targets`: the readings name their targets, adjusted with the tracker
// (shared_targets.h); the calibration JSON, the residuals and the adjusted targets.
int RunCalibrateWithTargets(eocal::CalibrateOptions options) {
  CheckFlagsTakeEffectWithTargets(options);
  // The report needs the residuals and their outlier flags even when the JSON omits them.
  if (!FLAGS_report.empty()) options.include_residuals = true;
  eocal::OutputFiles outputs;
  AddInputFlags(&outputs);
  outputs.AddInput("--targets", FLAGS_targets);
  outputs.AddOutput("--output", FLAGS_output);
  outputs.AddOutput("--residuals_output", FLAGS_residuals_output);
  outputs.AddOutput("--targets_output", FLAGS_targets_output);
  outputs.AddOutput("--report", FLAGS_report);
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  std::optional<eocal::GeodeticPosition> station;
  if (!FLAGS_station.empty()) station = eocal::ParseStation(FLAGS_station);
  const eocal::Network survey = eocal::ReadSurveyWithTargets(
      eocal::NetworkCsvFile(FLAGS_observations), eocal::NetworkCsvFile(FLAGS_targets),
      eocal::SurveyTracker(options, ConventionFromFlags()), station);
  const eocal::SharedTargetsCalibration c = eocal::CalibrateWithTargets(options, survey);
  const eocal::CalibrationRecord& record = c.record;
  PrintVerdict(record);
  PrintRecord(record);
  PrintTargetsVerdict(c.result);
  // The readings with the adjusted targets as references, for the table and the report only
  // (the record has its residuals).
  const bool needs_adjusted = FLAGS_residuals_table > 0 || !FLAGS_report.empty();
  const eocal::ObservationSet adjusted =
      needs_adjusted ? eocal::TrackerObservations(survey, c.result, 0) : eocal::ObservationSet();
  PrintResidualsTable(record, adjusted, FLAGS_residuals_table);
  std::fflush(Messages());
  StageRecord(record, &outputs);
  if (!FLAGS_targets_output.empty())
    outputs.Stage("--targets_output", eocal::FormatAdjustedTargetsCsv(survey, c.result));
  if (!FLAGS_report.empty()) {
    // The references are the adjusted targets; the paper's flow, which takes them as exact, is
    // not run.
    eocal::ReportOptions ro;
    ro.observations_path = FLAGS_observations + " with the targets of " + FLAGS_targets;
    ro.created = ReportDateNow();
    outputs.Stage("--report", eocal::RenderHtmlReport(record, adjusted, {}, ro));
  }
  outputs.Commit();
  for (const char* flag : {"--output", "--residuals_output", "--targets_output", "--report"})
    if (!outputs.PathOf(flag).empty())
      std::fprintf(Messages(), "wrote %s\n", outputs.PathOf(flag).c_str());
  return UnusableExit(record);
}

int RunCalibrate() {
  eocal::CalibrateOptions options = CalibrateOptionsFromFlags();
  if (!FLAGS_targets_output.empty() && FLAGS_targets.empty())
    throw UsageError("--targets_output without --targets: there are no adjusted targets",
                     "give the targets file (--targets=targets.csv), or drop --targets_output");
  if (!FLAGS_targets.empty()) return RunCalibrateWithTargets(options);
  CheckOptionFlagsTakeEffect(options, !FLAGS_report.empty());
  // The report needs the residuals and their outlier flags even when the JSON omits them.
  if (!FLAGS_report.empty()) options.include_residuals = true;
  // Every output is checked before the work, and written only when all are ready.
  eocal::OutputFiles outputs;
  AddInputFlags(&outputs);
  outputs.AddOutput("--output", FLAGS_output);
  outputs.AddOutput("--tpoint_output", FLAGS_tpoint_output);
  outputs.AddOutput("--report", FLAGS_report);
  outputs.AddOutput("--residuals_output", FLAGS_residuals_output);
  if (!FLAGS_residuals_output.empty() && !FLAGS_residuals)
    throw UsageError("--residuals_output with --residuals=false", "drop one of the flags");
  if (FLAGS_residuals_table != 0 && !FLAGS_residuals)
    throw UsageError(
        "--residuals_table with --residuals=false: there would be no residuals to "
        "print",
        "drop one of the flags");
  if (FLAGS_residuals_table < 0) throw UsageError("--residuals_table must be >= 0 (0: no table)");
  if (FLAGS_tpoint_south_zero &&
      (options.refine.terms[eocal::kTermNRX] || options.refine.terms[eocal::kTermNRY]))
    throw UsageError(
        "NRX and NRY with --tpoint_south_zero: they have no form in TPOINT's S=0 azimuth "
        "convention (the mirrored azimuth turns a right Nasmyth into a left one)",
        "read the run in north_cw (without --tpoint_south_zero) to fit them");
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);

  eocal::ObservationSet set = ReadObservationsFromFlags();
  // Angles only: the ranges dropped here, once, not copied away by every refinement.
  if (options.method == eocal::Method::kCeres && !options.refine.use_ranges) set.DropGimbalRanges();
  eocal::CalibrationRecord record;
  eocal::CalibrateSummary summary;
  VLOG(1) << "calibrating with method " << eocal::MethodName(options.method);
  eocal::Calibrate(options, set, &record, &summary);
  VLOG(1) << "estimation took " << summary.seconds << " s";
  PrintVerdict(record);
  PrintRecord(record);
  if (FLAGS_tpoint_south_zero) PrintTpointTerms(record);
  if (record.refinement) {
    for (const auto& c : record.refinement->summary.strong_correlations)
      VLOG(1) << "strongly correlated: " << eocal::ParameterName(c.a) << " and "
              << eocal::ParameterName(c.b) << " (" << c.value << ")";
  }
  std::fprintf(Messages(), "%s\n",
               summary.full.empty() ? summary.brief.c_str() : summary.full.c_str());
  PrintResidualsTable(record, set, FLAGS_residuals_table);
  if (record.cross_validation) PrintCrossValidation(*record.cross_validation);
  if (record.term_selection) PrintTermSelection(*record.term_selection);
  std::fflush(Messages());
  const auto write_start = std::chrono::steady_clock::now();
  StageRecord(record, &outputs);
  if (!FLAGS_tpoint_output.empty()) outputs.Stage("--tpoint_output", TermListOf(record));
  if (!FLAGS_report.empty()) outputs.Stage("--report", ReportOf(options, set, record));
  outputs.Commit();
  VLOG(1) << "outputs written in "
          << std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count()
          << " s";
  for (const char* flag : {"--output", "--residuals_output", "--tpoint_output", "--report"})
    if (!outputs.PathOf(flag).empty())
      std::fprintf(Messages(), "wrote %s\n", outputs.PathOf(flag).c_str());
  return UnusableExit(record);
}

extern const Command kCalibrateCommand;
const Command kCalibrateCommand = {
    "calibrate",
    "fit the 7 calibration parameters to an observations CSV and write the calibration JSON",
    "  eocal calibrate --observations=FILE.csv [--method=ceres|svd|paper]\n"
    "                  [--azimuth=north_cw|x_ccw] [--station=LAT,LON,H] "
    "[--output=CALIBRATION.json]\n"
    "                  [--loss=cauchy] [--sigma_arcsec=5] [--sigma_range_m=0.5] [--fix=...]\n\n"
    "Example (the paper's example, which uses the x_ccw convention):\n"
    "  eocal calibrate --observations=tests/data/paper_example.csv --azimuth=x_ccw \\\n"
    "                  --method=paper --output=cal.json\n"
    "Example (a survey in metres, robust joint refinement):\n"
    "  eocal calibrate --observations=survey.csv --sigma_arcsec=5 --sigma_range_m=0.3 \\\n"
    "                  --loss=cauchy --output=cal.json\n\n"
    "Exit status: 0 a usable calibration; 4 a calibration that is not usable (diverged, not\n"
    "converged, rank deficient, blunder-pulled, residuals > 3 x the a priori sigmas: the reasons\n"
    "are printed; the outputs are written with \"usable\": false, and `eocal apply` refuses them;\n"
    "--allow_unusable exits 0); 1 an error in the data or files (nothing written); 2 a usage "
    "error.",
    {{"observations",
      "Observations: a CSV (docs/formats.md) or a TPOINT INDAT file (--format); - reads standard "
      "input. Required."},
     {"output",
      "The calibration JSON to write (docs/formats.md), atomically with the other outputs; "
      "without it the result is only printed."},
     "method",
     "azimuth",
     "station",
     "refraction_k",
     "paper_tolerance_deg",
     "paper_max_iterations",
     "initial_pitch_offset_deg",
     "residuals",
     "loss",
     "loss_scale_arcsec",
     "sigma_arcsec",
     "sigma_range_m",
     "fix",
     "initial",
     "use_ranges",
     "outlier_threshold",
     "refit",
     "max_iterations",
     "evaluation",
     "data_snooping",
     "cross_validate",
     "w_test_alpha",
     "test_power",
     "threads",
     "report",
     "progress",
     {"v",
      "Verbosity of the diagnostics on stderr: 0 (default) warnings and errors only, 1 phases and "
      "timings."},
     "format",
     "tpoint_south_zero",
     "terms",
     "harmonic_frequency",
     "tpoint_output",
     "max_input_mb",
     "exclude",
     "residuals_table",
     "residuals_output",
     {"allow_unusable",
      "Exit 0 although the calibration is not usable (its outputs are written either way, with "
      "\"usable\": false, and `eocal apply` refuses them without its own --allow_unusable)."},
     "length_unit",
     {"targets",
      "A targets CSV (docs/bundle.md, \"One tracker, shared targets\"): "
      "id,e_m,n_m,u_m[,sigma_m or sigma_h_m,sigma_v_m] in the survey's local frame (or "
      "lat_deg,lon_deg,h_m with --station). The observations are then readings that name their "
      "targets (id,gimbal_az_deg,gimbal_el_deg[,gimbal_range_m,weight,face]): repeated sightings "
      "of a target share its position, adjusted with the tracker."},
     "targets_output"},
    &RunCalibrate};

}  // namespace eocal_cli
