// Flags shared by several subcommands, and the helpers that turn them into library options.
#include "common_flags.h"

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>

#include "cli.h"
#include "eocal/calibrate.h"
#include "eocal/calibrate_options.h"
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
DEFINE_string(azimuth, "north_cw",
              "Azimuth convention of every azimuth in the file: north_cw (clockwise from North) "
              "or x_ccw (the paper's, counter-clockwise from +x).");
DEFINE_string(station, "",
              "Station WGS84 position LAT,LON,H (degrees, degrees, ellipsoidal metres); needed "
              "for geodetic references (ref_lat_deg, ref_lon_deg, ref_h_m).");
DEFINE_double(refraction_k, 0.0,
              "Terrestrial refraction coefficient k for geodetic references (0 = off; 0.13 is "
              "typical, about 10 arcsec at 5 km).");
DEFINE_string(format, "auto",
              "Input format: csv (observations CSV), tpoint (TPOINT INDAT pointing file: stars, "
              "north_cw), or auto (tpoint when the file has option records or no CSV header).");
DEFINE_bool(tpoint_south_zero, false,
            "TPOINT input: azimuths count from South (S=0, E=90), converted by A = 180 - A_file.");
// The calibration options' flags, made from the option table (calibrate_options.h): name, default
// and help are the table's, as are Python's keywords and the manifest's columns.
namespace {
const eocal::CalibrateOption& Spec(const char* name) {
  const eocal::CalibrateOption* o = eocal::FindCalibrateOption(name);
  if (o == nullptr) std::abort();  // a flag below that the table lacks: a programming error
  return *o;
}
// The help of a table option as --help shows it: the methods it acts for first.
const char* FlagHelp(const char* name) {
  static std::map<std::string, std::string>* helps = new std::map<std::string, std::string>;
  const eocal::CalibrateOption& o = Spec(name);
  std::string& h = (*helps)[name];
  if (h.empty()) h = (o.methods == eocal::kForCeres ? "ceres: " : "") + o.help;
  return h.c_str();
}
}  // namespace
#define EOCAL_OPTION_STRING(name) \
  DEFINE_string(name, Spec(#name).default_value.c_str(), FlagHelp(#name))
#define EOCAL_OPTION_DOUBLE(name) \
  DEFINE_double(name, std::strtod(Spec(#name).default_value.c_str(), nullptr), FlagHelp(#name))
#define EOCAL_OPTION_INT32(name) \
  DEFINE_int32(name, std::atoi(Spec(#name).default_value.c_str()), FlagHelp(#name))
#define EOCAL_OPTION_BOOL(name) \
  DEFINE_bool(name, Spec(#name).default_value == "true", FlagHelp(#name))
EOCAL_OPTION_STRING(method);
EOCAL_OPTION_STRING(loss);
EOCAL_OPTION_DOUBLE(loss_scale_arcsec);
EOCAL_OPTION_DOUBLE(sigma_arcsec);
EOCAL_OPTION_DOUBLE(sigma_range_m);
EOCAL_OPTION_BOOL(use_ranges);
EOCAL_OPTION_STRING(terms);
EOCAL_OPTION_INT32(harmonic_frequency);
EOCAL_OPTION_STRING(fix);
EOCAL_OPTION_STRING(initial);
EOCAL_OPTION_DOUBLE(outlier_threshold);
EOCAL_OPTION_BOOL(refit);
EOCAL_OPTION_INT32(max_iterations);
EOCAL_OPTION_STRING(evaluation);
EOCAL_OPTION_INT32(threads);
EOCAL_OPTION_BOOL(residuals);
EOCAL_OPTION_INT32(cross_validate);
EOCAL_OPTION_BOOL(data_snooping);
EOCAL_OPTION_DOUBLE(w_test_alpha);
EOCAL_OPTION_DOUBLE(test_power);
EOCAL_OPTION_DOUBLE(paper_tolerance_deg);
EOCAL_OPTION_INT32(paper_max_iterations);
EOCAL_OPTION_DOUBLE(initial_pitch_offset_deg);
DEFINE_string(length_unit, "m",
              "The name of the survey's length unit (ranges, positions, the offset T, RC): the "
              "terminal, the report and the JSON label lengths with it; the numbers are used as "
              "read (1-16 letters).");
DEFINE_bool(allow_unusable, false,
            "calibrate: exit 0 although the calibration is not usable (it is written either "
            "way, with \"usable\": false); apply: use a calibration marked not usable.");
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

eocal::ReadObservationsOptions ReadOptionsFromFlags() {
  eocal::ReadObservationsOptions read;
  if (!eocal::ParseObservationFormat(FLAGS_format, &read.format))
    throw UsageError("invalid --format '" + FLAGS_format + "'", "use --format=auto, csv or tpoint");
  read.convention = ConventionFromFlags();
  if (!FLAGS_station.empty()) read.station = eocal::ParseStation(FLAGS_station);
  read.refraction_k = FLAGS_refraction_k;
  read.tpoint_south_zero = FLAGS_tpoint_south_zero;
  read.length_unit = FLAGS_length_unit;
  read.max_bytes = MaxInputBytesFromFlags();
  read.num_threads = ThreadsFromFlags();
  return read;
}

namespace {
std::string& TpointCaptionStore() {
  static std::string caption;
  return caption;
}
}  // namespace

const std::string& TpointCaptionOfObservations() { return TpointCaptionStore(); }

eocal::ObservationSet ReadObservationsFromFlags() {
  if (FLAGS_observations.empty())
    throw UsageError("--observations is required",
                     "give the observations CSV: --observations=FILE.csv (- for standard input)");
  eocal::ReadObservationsOptions read = ReadOptionsFromFlags();
  // Masked by the reader, which knows a TPOINT file's star numbers ([0044] or 44).
  read.exclude = SplitList(FLAGS_exclude);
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
    // An id of --exclude that no observation has is a usage error.
    if (summary.masking) throw UsageError("--exclude: " + e.message(), e.hint());
    throw;
  }
  progress.Done();
  TpointCaptionStore() = summary.tpoint_caption;
  VLOG(1) << "read " << set.size() << " observations from " << FLAGS_observations << " ("
          << eocal::ObservationFormatName(summary.format) << ") in "
          << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() << " s"
          << (summary.csv.geodetic ? ", geodetic references" : "");
  for (const std::string& w : summary.csv.warnings)
    std::fprintf(stderr, "eocal: warning: %s\n", w.c_str());
  return set;
}

std::vector<std::string> GivenOptionFlags() {
  std::vector<std::string> given;
  for (const eocal::CalibrateOption& o : eocal::CalibrateOptionTable())
    if (FlagGiven(o.name.c_str())) given.push_back(o.name);
  return given;
}

// The table's text in the command's spelling: "use method ceres" -> "use --method=ceres".
std::string SpelledAsFlags(std::string text) {
  for (const eocal::CalibrateOption& o : eocal::CalibrateOptionTable()) {
    for (const char* verb : {"use ", "add ", "with "}) {
      const std::string from = verb + o.name + " ";
      for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + 1)) {
        const size_t start = at + from.size();
        const size_t end = std::min(text.find_first_of(" ()", start), text.size());
        text.replace(at, end - at, verb + ("--" + o.name + "=") + text.substr(start, end - start));
      }
    }
  }
  return text;
}

void CheckOptionFlagsTakeEffect(const eocal::CalibrateOptions& options, bool report_runs_paper_flow,
                                const std::string& where) {
  const std::optional<eocal::InertOption> inert =
      eocal::FindInertOption(options, GivenOptionFlags(), report_runs_paper_flow);
  if (!inert) return;
  const std::string also = inert->and_because.empty()
                               ? ""
                               : " and --" + inert->and_because + "=" + inert->and_because_value;
  throw UsageError("--" + inert->name + " has no effect with --" + inert->because + "=" +
                       inert->because_value + also + where + ": " + SpelledAsFlags(inert->reason),
                   SpelledAsFlags(inert->hint));
}

void CheckSigmaRangeTakesEffect(bool use_ranges, const std::string& where) {
  if (!use_ranges && FlagGiven("sigma_range_m"))
    throw UsageError(
        "--sigma_range_m has no effect with --use_ranges=false" + where + ": no range is used",
        "drop one of the flags");
}

eocal::CalibrateOptions CalibrateOptionsFromFlags(bool check_method_flags) {
  eocal::CalibrateOptions options;
  for (const eocal::CalibrateOption& o : eocal::CalibrateOptionTable()) {
    std::string value;
    if (!gflags::GetCommandLineOption(o.name.c_str(), &value)) std::abort();  // see Spec()
    try {
      eocal::SetCalibrateOption(o.name, value, "--" + o.name, &options);
    } catch (const eocal::Error& e) {
      throw UsageError(e.message(), e.hint());
    }
  }
  if (options.select_terms && eocal::AnyTerm(options.refine.fixed.terms))
    throw UsageError("--fix of a term with --terms=auto", "drop the term from --fix");
  if (check_method_flags) {
    CheckOptionFlagsTakeEffect(options, true, "");
  } else {  // compare: every method runs, the refinement among them
    eocal::CalibrateOptions ceres = options;
    ceres.method = eocal::Method::kCeres;
    CheckOptionFlagsTakeEffect(ceres, true, "");
  }
  if (!options.initial_path.empty()) {
    eocal::ReadInitialCalibration(&options);
    if (options.refine.initial_calibration->convention != ConventionFromFlags())
      throw eocal::Error(
          "--initial " + FLAGS_initial + " is in the " +
              eocal::AzimuthConventionName(options.refine.initial_calibration->convention) +
              " azimuth convention, the observations in " + FLAGS_azimuth,
          "give an initial calibration in the observations' convention");
  }
  std::string error;
  if (!options.refine.IsValid(&error)) throw UsageError("invalid refinement flags: " + error);
  return options;
}

}  // namespace eocal_cli
