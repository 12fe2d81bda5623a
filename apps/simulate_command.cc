// `eocal simulate`: a survey with a known truth -> observations CSV + truth JSON.
#include <gflags/gflags.h>

#include <cstdio>
#include <iterator>
#include <vector>

#include "cli.h"
#include "common_flags.h"
#include "eocal/calibration_json.h"
#include "eocal/csv_writer.h"
#include "eocal/geodetic.h"
#include "eocal/network.h"
#include "eocal/network_csv.h"
#include "eocal/output_files.h"
#include "eocal/simulate.h"

DEFINE_string(truth, "",
              "simulate: the truth as a calibration JSON (overrides the parameter flags).");
DEFINE_string(truth_output, "", "simulate: where to write the truth (calibration JSON schema).");
DEFINE_double(roll_deg, 0.1, "simulate: true roll (deg).");
DEFINE_double(pitch_deg, -0.2, "simulate: true pitch (deg).");
DEFINE_double(yaw_deg, 12.0, "simulate: true yaw (deg).");
DEFINE_double(tx, 0.15, "simulate: true translation x (length unit, metres).");
DEFINE_double(ty, -0.10, "simulate: true translation y (length unit, metres).");
DEFINE_double(tz, 0.25, "simulate: true translation z (length unit, metres).");
DEFINE_double(pitch_offset_deg, -0.05, "simulate: true pitch offset (deg).");
DEFINE_double(ca_arcsec, 0.0, "simulate: true collimation CA (arcsec; north_cw).");
DEFINE_double(npae_arcsec, 0.0,
              "simulate: true axes non-perpendicularity NPAE (arcsec; north_cw).");
DEFINE_double(tf_arcsec, 0.0, "simulate: true tube flexure TF (arcsec; north_cw).");
DEFINE_double(rc_m, 0.0, "simulate: true laser range constant RC (length unit).");
DEFINE_double(rs_ppm, 0.0, "simulate: true laser range scale RS (ppm).");
DEFINE_double(tx_arcsec, 0.0, "simulate: true TX, cot E term (arcsec; north_cw).");
DEFINE_string(term_truth, "",
              "simulate: true values of any terms, NAME:VALUE in the term's unit (arcsec for the "
              "axis, first-order and harmonic terms), e.g. HASA2:1.5,HESE:-20,NRX:3 "
              "(docs/terms.md; north_cw). A term given here may not also have its own flag.");
DEFINE_int32(num_targets, 50, "simulate: number of observations.");
DEFINE_double(min_az_deg, 0.0, "simulate: azimuth span start (deg).");
DEFINE_double(max_az_deg, 360.0, "simulate: azimuth span end (deg).");
DEFINE_double(min_el_deg, -2.0, "simulate: elevation span start (deg).");
DEFINE_double(max_el_deg, 45.0, "simulate: elevation span end (deg).");
DEFINE_double(min_range_m, 300.0, "simulate: target range span start (length unit).");
DEFINE_double(max_range_m, 5000.0, "simulate: target range span end (length unit).");
DEFINE_double(angle_noise_arcsec, 5.0,
              "simulate: gimbal angle noise, one sigma on the sky (arcsec): the azimuth "
              "reading's is this / cos E, as calibrate's --sigma_arcsec means.");
DEFINE_bool(angle_noise_on_encoders, false,
            "simulate: the old rule: --angle_noise_arcsec on both encoder readings (the "
            "azimuth's on-sky noise is then smaller by cos E).");
DEFINE_double(range_noise_m, 0.3, "simulate: laser range noise, one sigma (length unit).");
DEFINE_double(gps_noise_m, 0.0,
              "simulate: reference position noise per axis, one sigma (length unit).");
DEFINE_double(target_sigma_m, 0.0,
              "simulate: survey error of each target position per axis, one sigma (length "
              "unit), declared in the ref_sigma_m column for the errors-in-variables fit (the "
              "noise of --gps_noise_m, which is undeclared; give one of them).");
DEFINE_int32(num_trackers, 0,
             "simulate: a site of this many trackers (0: one survey) sharing --num_targets "
             "targets, written to --output_dir as observations.csv, targets.csv, trackers.csv "
             "(eocal adjust's inputs) and truth.json (docs/bundle.md). The term flags given "
             "(--ca_arcsec ... --rs_ppm) are every tracker's truth and its trackers.csv terms.");
DEFINE_double(known_fraction, 1.0 / 3.0,
              "simulate: with --num_trackers, the fraction of the targets that are surveyed "
              "(known, with --target_sigma_m); the others are unknown.");
DEFINE_int32(sightings, 1,
             "simulate: with --num_trackers, the readings of each target by each tracker, each "
             "with its own noise (repeated sightings of one position: with --num_trackers=1, the "
             "inputs of `eocal calibrate --targets`), in [1, 100].");
DEFINE_double(outlier_fraction, 0.0,
              "simulate: fraction of observations with a gross reading error.");
DEFINE_double(outlier_size_deg, 1.0,
              "simulate: size of the gross errors (deg; uniform in [size/4, size] on each angle).");
DEFINE_bool(gimbal_ranges, true, "simulate: write laser ranges (gimbal_range_m).");
DEFINE_bool(directions, false,
            "simulate: references as directions (targets at infinity, no ranges).");
DEFINE_uint64(seed, 1, "simulate: random seed; the same seed gives the same files.");

DECLARE_string(output_dir);

namespace eocal_cli {
namespace {

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

// --term_truth: any term's true value (NAME:VALUE,...), each not already in the truth.
void AddTermTruth(eocal::Calibration* truth) {
  if (FLAGS_term_truth.empty()) return;
  std::vector<std::pair<int, double>> values;
  std::string error;
  if (!eocal::ParseTermValues(FLAGS_term_truth, &values, &error))
    throw UsageError("--term_truth: " + error, "give NAME:VALUE,... e.g. HASA2:1.5,HESE:-20");
  for (const auto& [term, value] : values) {
    if (truth->TermValue(term) != 0.0)
      throw UsageError(std::string("--term_truth gives ") + eocal::TermName(term) +
                           ", which the truth already has (its own flag or --truth)",
                       "give each term once");
    truth->SetTermValue(term, value);
  }
}

// The survey's design and noise, from the flags.
eocal::SimulationOptions SimulationOptionsFromFlags() {
  eocal::SimulationOptions sim;
  sim.num_targets = FLAGS_num_targets;
  sim.min_az_deg = FLAGS_min_az_deg;
  sim.max_az_deg = FLAGS_max_az_deg;
  sim.min_el_deg = FLAGS_min_el_deg;
  sim.max_el_deg = FLAGS_max_el_deg;
  sim.min_range = FLAGS_min_range_m;
  sim.max_range = FLAGS_max_range_m;
  sim.angle_noise_arcsec = FLAGS_angle_noise_arcsec;
  sim.angle_noise_on_sky = !FLAGS_angle_noise_on_encoders;
  sim.range_noise = FLAGS_range_noise_m;
  if (!eocal::SetPositionNoise(FLAGS_gps_noise_m, FLAGS_target_sigma_m, &sim))
    throw UsageError("--gps_noise_m and --target_sigma_m are both given",
                     "give one: --target_sigma_m declares the noise (ref_sigma_m), --gps_noise_m "
                     "hides it from the fit");
  if (FLAGS_target_sigma_m != 0.0 && FLAGS_directions)
    throw UsageError("--target_sigma_m with --directions",
                     "a direction has no position to survey; drop one of the flags");
  sim.outlier_fraction = FLAGS_outlier_fraction;
  sim.outlier_size_deg = FLAGS_outlier_size_deg;
  sim.gimbal_ranges = FLAGS_gimbal_ranges;
  sim.reference_ranges = !FLAGS_directions;
  sim.seed = FLAGS_seed;
  return sim;
}

// The flags that give the truth (its values and convention).
constexpr const char* kTruthFlags[] = {
    "roll_deg",  "pitch_deg",   "yaw_deg",   "tx",        "ty",   "tz",     "pitch_offset_deg",
    "ca_arcsec", "npae_arcsec", "tf_arcsec", "tx_arcsec", "rc_m", "rs_ppm", "azimuth"};

// `--num_trackers=N`: a site for `eocal adjust`.
int RunSimulateSite() {
  // The site draws each tracker's truth itself (SimulateSite()), over the full azimuth circle.
  // Its trackers take the axis and range terms' flags (each tracker's truth, and `terms`).
  std::vector<const char*> inert(std::begin(kTruthFlags), std::end(kTruthFlags) - 7);
  inert.push_back("azimuth");
  for (const char* flag :
       {"output", "truth_output", "truth", "station", "directions", "gps_noise_m", "term_truth",
        "min_az_deg", "max_az_deg", "angle_noise_on_encoders"})
    inert.push_back(flag);
  for (const char* flag : inert)
    if (FlagGiven(flag))
      throw UsageError("--" + std::string(flag) + " has no effect with --num_trackers",
                       "a site takes --num_targets, --known_fraction, --target_sigma_m, the "
                       "noise, outlier, span, term (--ca_arcsec ... --rs_ppm) and --seed flags");
  if (FLAGS_output_dir.empty())
    throw UsageError("--num_trackers needs --output_dir", "the directory for the site's files");
  eocal::SiteSimulationOptions o;
  o.num_trackers = FLAGS_num_trackers;
  o.num_targets = FLAGS_num_targets;
  o.known_fraction = FLAGS_known_fraction;
  o.target_sigma = FLAGS_target_sigma_m;
  o.min_range = FLAGS_min_range_m;
  o.max_range = FLAGS_max_range_m;
  o.min_el_deg = FLAGS_min_el_deg;
  o.max_el_deg = FLAGS_max_el_deg;
  o.angle_noise_arcsec = FLAGS_angle_noise_arcsec;
  o.range_noise = FLAGS_range_noise_m;
  o.ranges = FLAGS_gimbal_ranges;
  o.outlier_fraction = FLAGS_outlier_fraction;
  o.outlier_size_deg = FLAGS_outlier_size_deg;
  o.sightings = FLAGS_sightings;
  const double values[eocal::kNumTerms] = {FLAGS_ca_arcsec, FLAGS_npae_arcsec, FLAGS_tf_arcsec,
                                           FLAGS_tx_arcsec, FLAGS_rc_m,        FLAGS_rs_ppm};
  const char* flags[eocal::kNumTerms] = {"ca_arcsec", "npae_arcsec", "tf_arcsec",
                                         "tx_arcsec", "rc_m",        "rs_ppm"};
  for (int t = 0; t < eocal::kNumTerms; ++t)
    if (FlagGiven(flags[t])) o.terms.emplace_back(t, values[t]);
  o.seed = FLAGS_seed;
  std::string why;
  if (!o.IsValid(&why))
    throw UsageError(why,
                     "--num_trackers, --num_targets, --known_fraction, --target_sigma_m, "
                     "--min_range_m, --max_range_m, --min_el_deg, --max_el_deg, the noises, "
                     "--outlier_fraction, --outlier_size_deg, --sightings, the term flags");
  const eocal::SimulatedSite site = eocal::SimulateSite(o);
  eocal::WriteSimulatedSite(site, FLAGS_output_dir);
  std::fprintf(Messages(), "wrote %s: %d trackers, %d targets (%zu observations)\n",
               FLAGS_output_dir.c_str(), o.num_trackers, o.num_targets,
               site.network.observations.size());
  return 0;
}

}  // namespace

int RunSimulate() {
  if (FLAGS_num_trackers != 0) {
    if (FLAGS_num_trackers < 1 || FLAGS_num_trackers > 1000)
      throw UsageError("--num_trackers must be in [1, 1000]", "or 0 for one survey");
    return RunSimulateSite();
  }
  for (const char* flag : {"output_dir", "known_fraction", "sightings"})
    if (FlagGiven(flag))
      throw UsageError(std::string("--") + flag + " has no effect without --num_trackers",
                       "give --num_trackers=N for a site, or --output=FILE.csv for one survey");
  if (FLAGS_output.empty())
    throw UsageError("--output is required",
                     "give the observations CSV to write: --output=survey.csv");
  eocal::OutputFiles outputs;
  outputs.AddInput("--truth", FLAGS_truth);
  outputs.AddOutput("--output", FLAGS_output);
  outputs.AddOutput("--truth_output", FLAGS_truth_output);
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  eocal::Calibration truth;
  if (!FLAGS_truth.empty()) {
    // The truth's values and convention are its JSON's: the flags that would set them are errors.
    for (const char* flag : kTruthFlags)
      if (FlagGiven(flag))
        throw UsageError("--" + std::string(flag) + " has no effect with --truth: the truth is " +
                             FLAGS_truth + "'s (its values and azimuth convention)",
                         "drop --" + std::string(flag) + ", or drop --truth");
    truth = eocal::ReadCalibrationJson(FLAGS_truth).calibration;
  } else {
    // Each truth flag within its parameter's bound, checked before any wrapping (parameters.h).
    const std::pair<const char*, std::pair<double, const eocal::ParameterInfo*>> truths[] = {
        {"roll_deg", {FLAGS_roll_deg, &eocal::InfoOfParameter(eocal::kRoll)}},
        {"pitch_deg", {FLAGS_pitch_deg, &eocal::InfoOfParameter(eocal::kPitch)}},
        {"yaw_deg", {FLAGS_yaw_deg, &eocal::InfoOfParameter(eocal::kYaw)}},
        {"tx", {FLAGS_tx, &eocal::InfoOfParameter(eocal::kTx)}},
        {"ty", {FLAGS_ty, &eocal::InfoOfParameter(eocal::kTy)}},
        {"tz", {FLAGS_tz, &eocal::InfoOfParameter(eocal::kTz)}},
        {"pitch_offset_deg",
         {FLAGS_pitch_offset_deg, &eocal::InfoOfParameter(eocal::kPitchOffset)}},
        {"ca_arcsec", {FLAGS_ca_arcsec, &eocal::InfoOfTerm(eocal::kTermCA)}},
        {"npae_arcsec", {FLAGS_npae_arcsec, &eocal::InfoOfTerm(eocal::kTermNPAE)}},
        {"tf_arcsec", {FLAGS_tf_arcsec, &eocal::InfoOfTerm(eocal::kTermTF)}},
        {"tx_arcsec", {FLAGS_tx_arcsec, &eocal::InfoOfTerm(eocal::kTermTX)}},
        {"rc_m", {FLAGS_rc_m, &eocal::InfoOfTerm(eocal::kTermRC)}},
        {"rs_ppm", {FLAGS_rs_ppm, &eocal::InfoOfTerm(eocal::kTermRS)}}};
    for (const auto& [flag, value_info] : truths)
      if (!eocal::IsPlausibleValue(*value_info.second, value_info.first))
        throw UsageError("--" + std::string(flag) + "=" + FormatNumber(value_info.first) +
                             " is beyond its bound (at most " +
                             FormatNumber(value_info.second->max_abs) + " in magnitude)",
                         "give a truth a real tracker could have");
    truth = eocal::Calibration::FromParameters({FLAGS_roll_deg, FLAGS_pitch_deg, FLAGS_yaw_deg},
                                               Eigen::Vector3d(FLAGS_tx, FLAGS_ty, FLAGS_tz),
                                               FLAGS_pitch_offset_deg, ConventionFromFlags());
    truth.terms.arcsec = {FLAGS_ca_arcsec, FLAGS_npae_arcsec, FLAGS_tf_arcsec, FLAGS_tx_arcsec};
    truth.range_terms.constant_m = FLAGS_rc_m;
    truth.range_terms.scale_ppm = FLAGS_rs_ppm;
  }
  AddTermTruth(&truth);
  if ((truth.terms.Any() || truth.first_order.Any()) &&
      truth.convention != eocal::AzimuthConvention::kNorthClockwise)
    throw UsageError("axis terms are defined in the north_cw convention", "drop --azimuth=x_ccw");
  eocal::SimulationOptions sim = SimulationOptionsFromFlags();
  Progress progress("simulating");
  sim.progress = [&](double f) { progress.Update(f); };
  const eocal::SimulatedSurvey survey = eocal::Simulate(sim, truth);
  progress.Done();

  std::optional<eocal::LocalGeodeticFrame> frame;
  if (!FLAGS_station.empty()) {
    if (FLAGS_directions)
      throw UsageError("--station with --directions",
                       "geodetic references need ranges; drop one of the flags");
    frame.emplace(eocal::ParseStation(FLAGS_station));
  }
  eocal::CsvWriteOptions write;
  write.geodetic_frame = frame ? &*frame : nullptr;
  const eocal::EulerXyzDeg e = truth.Euler();
  char comment[512];
  std::snprintf(
      comment, sizeof(comment),
      "eocal simulate: %d observations, seed %llu, azimuth %s\n"
      "truth: roll %.9f pitch %.9f yaw %.9f deg, T (%.6f, %.6f, %.6f), d %.9f deg\n"
      "noise: angles %.3g arcsec %s, ranges %.3g, positions %.3g%s; outliers %.3g of size %.3g deg",
      sim.num_targets, static_cast<unsigned long long>(sim.seed),
      eocal::AzimuthConventionName(truth.convention), e.roll_deg, e.pitch_deg, e.yaw_deg,
      truth.translation_in_gimbal.x(), truth.translation_in_gimbal.y(),
      truth.translation_in_gimbal.z(), truth.pitch_offset_deg, sim.angle_noise_arcsec,
      sim.angle_noise_on_sky ? "on the sky" : "on the encoders", sim.range_noise,
      sim.position_noise, sim.declare_position_noise ? " (declared: ref_sigma_m)" : "",
      sim.outlier_fraction, sim.outlier_size_deg);
  write.comment = comment;
  if (frame) write.comment += "\nstation " + FLAGS_station + " (WGS84, ellipsoidal height)";
  outputs.Stage("--output", eocal::FormatObservationsCsv(survey.observations, write));
  if (!FLAGS_truth_output.empty()) {
    eocal::CalibrationRecord record;
    record.method = "truth";
    record.calibration = truth;
    record.num_observations = sim.num_targets;
    outputs.Stage("--truth_output", eocal::FormatCalibrationJson(record));
  }
  outputs.Commit();
  int outliers = 0;
  for (bool b : survey.is_outlier) outliers += b;
  std::fprintf(Messages(), "wrote %s: %d observations (%d gross outliers)\n", FLAGS_output.c_str(),
               sim.num_targets, outliers);
  if (!FLAGS_truth_output.empty())
    std::fprintf(Messages(), "wrote %s\n", FLAGS_truth_output.c_str());
  return 0;
}

extern const Command kSimulateCommand;
const Command kSimulateCommand = {
    "simulate",
    "write a simulated survey with a known truth (observations CSV and truth JSON)",
    "  eocal simulate --output=survey.csv [--truth_output=truth.json] [--num_targets=50]\n"
    "                 [--angle_noise_arcsec=5] [--range_noise_m=0.3] [--outlier_fraction=0]\n"
    "                 [--station=LAT,LON,H] [--seed=1]\n\n"
    "Example: a 300-target survey with 15% gross outliers, then its calibration:\n"
    "  eocal simulate --num_targets=300 --outlier_fraction=0.15 --output=survey.csv \\\n"
    "                 --truth_output=truth.json\n"
    "  eocal compare --observations=survey.csv --truth=truth.json",
    {{"output",
      "The observations CSV to write (local references, or WGS84 with --station). Required."},
     {"truth_output", "Also write the truth as a calibration JSON (\"method\": \"truth\")."},
     {"truth",
      "A calibration JSON whose values are the truth, instead of --roll_deg ... --rs_ppm."},
     {"azimuth", "Azimuth convention of the written survey and truth: north_cw or x_ccw."},
     "roll_deg",
     "pitch_deg",
     "yaw_deg",
     "tx",
     "ty",
     "tz",
     "pitch_offset_deg",
     "ca_arcsec",
     "npae_arcsec",
     "tf_arcsec",
     "tx_arcsec",
     "rc_m",
     "rs_ppm",
     "term_truth",
     "num_targets",
     "min_az_deg",
     "max_az_deg",
     "min_el_deg",
     "max_el_deg",
     "min_range_m",
     "max_range_m",
     "angle_noise_arcsec",
     "angle_noise_on_encoders",
     "range_noise_m",
     "gps_noise_m",
     "target_sigma_m",
     "num_trackers",
     "known_fraction",
     "sightings",
     {"output_dir", "With --num_trackers: the directory for the site's files."},
     "outlier_fraction",
     "outlier_size_deg",
     "gimbal_ranges",
     "directions",
     "station",
     "seed",
     "progress",
     {"v",
      "Verbosity of the diagnostics on stderr: 0 (default) warnings and errors only, 1 phases and "
      "timings."}},
    &RunSimulate};

}  // namespace eocal_cli
