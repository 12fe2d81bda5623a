// Flags shared by several subcommands, and the helpers that turn them into library options.
#include "common_flags.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "cli.h"
#include "eocal/calibrate.h"
#include "eocal/calibration_json.h"
#include "eocal/csv_reader.h"
#include "eocal/geodetic.h"
#include "eocal/output_files.h"
#include "eocal/parameters.h"
#include "eocal/read_observations.h"
#include "eocal/refine.h"
#include "eocal/tpoint.h"

DEFINE_string(observations, "", "Observations CSV (docs/formats.md). Required.");
DEFINE_string(output, "",
              "Output file, written atomically (a failed run leaves no file): calibrate: the "
              "calibration JSON (optional; without it the result is only printed); simulate: the "
              "observations CSV; apply: the results CSV.");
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
DEFINE_double(
    paper_tolerance_deg, 1e-7,
    "The paper's flow stops when the azimuth and elevation RMS are both below this (deg). The "
    "paper's flags act with --method=paper, and with ceres only through --initial=paper or the "
    "--report's convergence plot (otherwise they are an error).");
DEFINE_int32(paper_max_iterations, 10000,
             "The paper's flow: iteration cap (passes; it also stops when it diverges).");
DEFINE_double(initial_pitch_offset_deg, 0.0,
              "The paper's flow: pitch offset before the first pass (deg).");
DEFINE_string(format, "auto",
              "Input format: csv (observations CSV), tpoint (TPOINT INDAT pointing file: stars, "
              "north_cw), or auto (tpoint when the file has option records or no CSV header).");
DEFINE_bool(tpoint_south_zero, false,
            "TPOINT input: azimuths count from South (S=0, E=90), converted by A = 180 - A_file.");
// The --terms and --fix help lists come from the parameter vocabulary (parameters.h).
static const std::string kTermsHelp =
    "ceres: terms to fit besides the 7 parameters, comma-separated, case-insensitive: " +
    eocal::TermNamesText() +
    " (CA collimation, NPAE axes non-perpendicularity, TF tube flexure cos E, TX cot E: arcsec; "
    "RC laser range constant: length unit; RS laser range scale: ppm). Axis terms need north_cw; "
    "IA/IE/AN/AW are already the rotation and the pitch offset. auto[:CANDIDATES] chooses the "
    "terms "
    "the data support (BIC and |t| >= 3, the path printed; docs/statistics.md).";
static const std::string kFixHelp =
    "ceres: parameters held fixed at their initial values, comma-separated, case-insensitive: " +
    eocal::FixableNamesText() + " (a term only when it is fitted).";
DEFINE_string(terms, "", kTermsHelp.c_str());
DEFINE_bool(residuals, true, "Write per-observation residuals into the JSON.");
DEFINE_string(loss, "cauchy",
              "ceres: robust loss on the whitened residuals: none, huber, cauchy, soft_l1, arctan, "
              "tukey.");
DEFINE_double(loss_scale_arcsec, 0.0,
              "ceres: scale of the robust loss in arcsec (0 = 3 x --sigma_arcsec). The range "
              "residual uses the same scale in units of --sigma_range_m.");
DEFINE_double(
    sigma_arcsec, 5.0,
    "ceres: a priori standard deviation of a gimbal angle reading (arcsec). Sets the "
    "angle/range weighting; the covariance is scaled by the a posteriori variance factor.");
DEFINE_double(sigma_range_m, 0.5,
              "ceres: a priori standard deviation of a laser range (length unit of the survey, "
              "metres for real surveys).");
DEFINE_string(fix, "", kFixHelp.c_str());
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
DEFINE_string(evaluation, "batched",
              "ceres: how the solver evaluates the cost: batched (analytic Jacobians accumulated "
              "per block of observations) or autodiff (one automatically differentiated residual "
              "block per observation: the straightforward formulation, the same estimate to the "
              "solver's tolerance, about ten times slower and larger; the reference and the "
              "baseline of docs/performance.md).");
DEFINE_int32(cross_validate, 0,
             "ceres: K-fold cross-validation of the refinement (0: none; the number of targets: "
             "leave-one-out; repeated ids are held out together): the pointing error at "
             "directions not used in the fit, per axis, next to the fit's own RMS.");
DEFINE_bool(data_snooping, false,
            "ceres: Baarda's data snooping on the final least-squares fit: remove the observation "
            "of largest |w| beyond the critical value of --w_test_alpha, solve again, repeat; the "
            "removed ones are outliers (\"rejected\"). docs/statistics.md.");
DEFINE_double(w_test_alpha, 0.001,
              "ceres: family-wise significance of the w-tests over all residual components (the "
              "critical value grows with the survey so that a blunder-free survey is flagged with "
              "this probability).");
DEFINE_double(test_power, 0.8,
              "ceres: power of the w-test that sets the minimal detectable biases (MDB) and the "
              "bias-to-noise ratios.");
DEFINE_int32(threads, 0,
             "Threads for reading, the closed form, the solver, the tests and formatting the "
             "streamed residuals (0: every core of the machine; the library's num_threads "
             "options stay explicit, default 1).");
DEFINE_string(exclude, "",
              "Ids of observations to mask, comma-separated: left out of the fit, kept in the "
              "outputs (flagged \"masked\"), as with weight 0 in the CSV.");
DEFINE_int32(max_input_mb, 2048,
             "Largest input file read, in MiB (an input beyond it is an error, not an "
             "out-of-memory failure).");

namespace eocal_cli {

eocal::AzimuthConvention ConventionFromFlags() {
  eocal::AzimuthConvention c;
  if (!eocal::ParseAzimuthConvention(FLAGS_azimuth, &c))
    throw UsageError("invalid --azimuth '" + FLAGS_azimuth + "'",
                     "use --azimuth=north_cw or --azimuth=x_ccw");
  return c;
}

int ThreadsFromFlags() {
  if (FLAGS_threads < 0 || FLAGS_threads > eocal::RefineOptions::kMaxThreads)
    throw UsageError("--threads must be in [0, " +
                     std::to_string(eocal::RefineOptions::kMaxThreads) + "] (0: every core)");
  return FLAGS_threads > 0 ? FLAGS_threads : eocal::RefineOptions::EveryCore();
}

void AddInputFlags(eocal::OutputFiles* outputs) {
  outputs->AddInput("--observations", FLAGS_observations);
  if (FLAGS_initial != "closed_form" && FLAGS_initial != "paper")
    outputs->AddInput("--initial", FLAGS_initial);
}

size_t MaxInputBytesFromFlags() {
  if (FLAGS_max_input_mb < 1)
    throw UsageError("--max_input_mb must be >= 1", "the default is 2048 (2 GiB)");
  return static_cast<size_t>(FLAGS_max_input_mb) << 20;
}

void ExcludeFromFlags(eocal::ObservationSet* set) {
  try {
    eocal::MaskObservationsById(SplitList(FLAGS_exclude), set);
  } catch (const eocal::Error& e) {
    throw UsageError("--exclude: " + e.message(), e.hint());
  }
}

eocal::ReadObservationsOptions ReadOptionsFromFlags() {
  eocal::ReadObservationsOptions read;
  if (!eocal::ParseObservationFormat(FLAGS_format, &read.format))
    throw UsageError("invalid --format '" + FLAGS_format + "'", "use --format=auto, csv or tpoint");
  read.convention = ConventionFromFlags();
  if (!FLAGS_station.empty()) read.station = eocal::ParseStation(FLAGS_station);
  read.refraction_k = FLAGS_refraction_k;
  read.tpoint_south_zero = FLAGS_tpoint_south_zero;
  read.max_bytes = MaxInputBytesFromFlags();
  read.num_threads = ThreadsFromFlags();
  return read;
}

eocal::ObservationSet ReadObservationsFromFlags() {
  if (FLAGS_observations.empty())
    throw UsageError("--observations is required",
                     "give the observations CSV: --observations=FILE.csv (- for standard input)");
  eocal::ReadObservationsOptions read = ReadOptionsFromFlags();
  const auto start = std::chrono::steady_clock::now();
  SetActivity("reading " + FLAGS_observations);
  Progress progress("reading " + FLAGS_observations);
  read.progress = [&](double f) { progress.Update(f); };
  eocal::ReadObservationsSummary summary;
  eocal::ObservationSet set;
  try {
    set = eocal::ReadObservations(FLAGS_observations, read, &summary);
  } catch (const eocal::Error& e) {
    // The format's options are checked before its data: a flag that does not fit the format
    // read is a usage error.
    if (FLAGS_tpoint_south_zero && summary.format == eocal::ObservationFormat::kCsv)
      throw UsageError("--tpoint_south_zero is for TPOINT input, but " + FLAGS_observations +
                           " is read as an observations CSV",
                       "drop the flag, or give --format=tpoint");
    if (summary.format == eocal::ObservationFormat::kTpoint &&
        read.convention != eocal::AzimuthConvention::kNorthClockwise)
      throw UsageError("TPOINT files are read in the north_cw convention", "drop --azimuth");
    throw;
  }
  progress.Done();
  VLOG(1) << "read " << set.size() << " observations from " << FLAGS_observations << " ("
          << eocal::ObservationFormatName(summary.format) << ") in "
          << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() << " s"
          << (summary.csv.geodetic ? ", geodetic references" : "");
  for (const std::string& w : summary.csv.warnings)
    std::fprintf(stderr, "eocal: warning: %s\n", w.c_str());
  ExcludeFromFlags(&set);
  return set;
}

void CheckRefinementFlagsTakeEffect(const eocal::RefineOptions& ro, const std::string& where) {
  // The loss's scale and the refit of the inliers belong to a robust loss.
  if (ro.loss == eocal::LossType::kNone)
    for (const char* flag : {"loss_scale_arcsec", "refit"})
      if (FlagGiven(flag))
        throw UsageError("--" + std::string(flag) + " has no effect with --loss=none" + where +
                             ": it belongs to a robust loss",
                         "drop it, or choose a robust --loss (" + eocal::LossTypeNamesText() + ")");
  CheckSigmaRangeTakesEffect(ro.use_ranges, where);
}

void CheckSigmaRangeTakesEffect(bool use_ranges, const std::string& where) {
  if (!use_ranges && FlagGiven("sigma_range_m"))
    throw UsageError(
        "--sigma_range_m has no effect with --use_ranges=false" + where + ": no range is used",
        "drop one of the flags");
}

eocal::RefineOptions RefineOptionsFromFlags() {
  eocal::RefineOptions ro;
  if (!eocal::ParseLossType(FLAGS_loss, &ro.loss))
    throw UsageError("invalid --loss '" + FLAGS_loss + "'",
                     "use one of " + eocal::LossTypeNamesText());
  ro.loss_scale_arcsec = FLAGS_loss_scale_arcsec;
  ro.sigma_arcsec = FLAGS_sigma_arcsec;
  ro.sigma_range = FLAGS_sigma_range_m;
  ro.use_ranges = FLAGS_use_ranges;
  ro.outlier_threshold = FLAGS_outlier_threshold;
  ro.refit_without_outliers = FLAGS_refit;
  ro.max_iterations = FLAGS_max_iterations;
  if (FLAGS_evaluation == "batched") {
    ro.evaluation = eocal::RefineOptions::Evaluation::kBatched;
  } else if (FLAGS_evaluation == "autodiff") {
    ro.evaluation = eocal::RefineOptions::Evaluation::kAutoDiffPerObservation;
  } else {
    throw UsageError("invalid --evaluation '" + FLAGS_evaluation + "'",
                     "use batched (the default) or autodiff");
  }
  ro.data_snooping = FLAGS_data_snooping;
  ro.w_test_alpha = FLAGS_w_test_alpha;
  ro.test_power = FLAGS_test_power;
  ro.num_threads = ThreadsFromFlags();
  std::string error;
  if (!ro.fixed.Parse(FLAGS_fix, &error))
    throw UsageError("invalid --fix: " + error, "fixable: " + eocal::FixableNamesText());
  // --terms=auto[:CANDIDATES] is the term selection (CalibrateOptionsFromFlags()).
  if (FLAGS_terms.rfind("auto", 0) != 0 && !eocal::ParseTermList(FLAGS_terms, &ro.terms, &error))
    throw UsageError("invalid --terms: " + error,
                     "terms: " + eocal::TermNamesText() + ", or auto[:CANDIDATES]");
  ro.paper_flow.tolerance_deg = FLAGS_paper_tolerance_deg;
  ro.paper_flow.max_iterations = FLAGS_paper_max_iterations;
  ro.paper_flow.initial_pitch_offset_deg = FLAGS_initial_pitch_offset_deg;
  if (FLAGS_initial == "closed_form") {
    ro.initial_guess = eocal::InitialGuess::kClosedForm;
  } else if (FLAGS_initial == "paper") {
    ro.initial_guess = eocal::InitialGuess::kClosedFormThenPaper;
  } else {
    ro.initial_guess = eocal::InitialGuess::kGiven;
    ro.initial_calibration = eocal::ReadCalibrationJson(FLAGS_initial).calibration;
    if (ro.initial_calibration->convention != ConventionFromFlags())
      throw eocal::Error("--initial " + FLAGS_initial + " is in the " +
                             eocal::AzimuthConventionName(ro.initial_calibration->convention) +
                             " azimuth convention, the observations in " + FLAGS_azimuth,
                         "give an initial calibration in the observations' convention");
  }
  CheckRefinementFlagsTakeEffect(ro);
  if (!ro.IsValid(&error)) throw UsageError("invalid refinement flags: " + error);
  return ro;
}

// The flags only the paper's flow reads.
const char* const kPaperOnly[] = {"paper_tolerance_deg", "paper_max_iterations",
                                  "initial_pitch_offset_deg"};

void CheckFlagsForMethod(eocal::Method method, const std::string& where) {
  if (method == eocal::Method::kCeres) return;
  static const char* const kCeresOnly[] = {
      "loss",         "loss_scale_arcsec", "sigma_arcsec",   "sigma_range_m",
      "fix",          "initial",           "use_ranges",     "outlier_threshold",
      "refit",        "max_iterations",    "terms",          "data_snooping",
      "w_test_alpha", "test_power",        "cross_validate", "evaluation"};
  const std::string m = eocal::MethodName(method);
  for (const char* flag : kCeresOnly)
    if (FlagGiven(flag))
      throw UsageError("--" + std::string(flag) + " has no effect with --method=" + m + where +
                           ": it is a flag of the ceres refinement",
                       "drop it, or use --method=ceres");
  if (method == eocal::Method::kSvd)
    for (const char* flag : kPaperOnly)
      if (FlagGiven(flag))
        throw UsageError("--" + std::string(flag) + " has no effect with --method=svd" + where +
                             ": it is a flag of the paper's flow",
                         "drop it, or use --method=paper");
}

void CheckPaperFlagsTakeEffect(const eocal::CalibrateOptions& options, bool report_runs_paper_flow,
                               const std::string& where) {
  if (options.method != eocal::Method::kCeres || report_runs_paper_flow ||
      options.refine.initial_guess == eocal::InitialGuess::kClosedFormThenPaper)
    return;
  for (const char* flag : kPaperOnly)
    if (FlagGiven(flag))
      throw UsageError("--" + std::string(flag) + " has no effect with --method=ceres" + where +
                           " and --initial=" + FLAGS_initial +
                           ": the refinement runs the paper's flow only with --initial=paper",
                       "drop it, or add --initial=paper (the refinement then starts from the "
                       "paper's flow)");
}

eocal::CalibrateOptions CalibrateOptionsFromFlags(bool check_method_flags) {
  eocal::CalibrateOptions options;
  if (!eocal::ParseMethod(FLAGS_method, &options.method))
    throw UsageError("invalid --method '" + FLAGS_method + "'", "use --method=ceres, svd or paper");
  if (check_method_flags) CheckFlagsForMethod(options.method);
  options.include_residuals = FLAGS_residuals;
  if (FLAGS_cross_validate < 0) throw UsageError("--cross_validate must be >= 0 (0: none)");
  options.cross_validate_folds = FLAGS_cross_validate;
  options.refine = RefineOptionsFromFlags();
  if (FLAGS_terms == "auto" || FLAGS_terms.rfind("auto:", 0) == 0) {
    options.select_terms = true;
    std::string error;
    if (FLAGS_terms.size() > 5 &&
        !eocal::ParseTermList(FLAGS_terms.substr(5), &options.term_selection.candidates, &error))
      throw UsageError("invalid --terms=auto candidates: " + error,
                       "terms: " + eocal::TermNamesText());
    if (options.refine.fixed.Any() && eocal::AnyTerm(options.refine.fixed.terms))
      throw UsageError("--fix of a term with --terms=auto", "drop the term from --fix");
  } else if (FLAGS_terms.rfind("auto", 0) == 0) {
    throw UsageError("invalid --terms '" + FLAGS_terms + "'", "write --terms=auto or auto:CA,NPAE");
  }
  return options;
}

}  // namespace eocal_cli
