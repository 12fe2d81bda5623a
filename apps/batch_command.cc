// `eocal batch`: many surveys -> one calibration JSON each, a summary table and a drift report.
#include <gflags/gflags.h>
#include <glob.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli.h"
#include "common_flags.h"
#include "eocal/batch.h"
#include "eocal/output_files.h"

DEFINE_string(manifest, "",
              "batch: the manifest CSV, one survey per line (docs/batch.md): observations, and "
              "optional name, label and per-survey overrides of the flags.");
DEFINE_string(output_dir, "",
              "batch: the directory (created with its parents when missing) for NAME.json (and "
              "NAME.html), summary.csv, summary.json and drift.html.");
DEFINE_bool(force, false,
            "batch: calibrate every survey, also those whose outputs are newer than their inputs.");
DEFINE_bool(reports, false, "batch: also write each survey's HTML report (NAME.html).");
DEFINE_string(shard, "",
              "batch: I/N runs every N-th survey starting at the I-th (0-based), e.g. "
              "--shard=$SLURM_ARRAY_TASK_ID/16; its summary is summary.I-of-N.csv.");
DEFINE_double(drift_sigmas, 0.0,
              "batch: the drift report flags a step between consecutive labelled calibrations "
              "(beyond their trend) beyond this many combined sigmas; 0: the family-wise "
              "critical value at --drift_alpha over every step tested.");
DEFINE_double(drift_alpha, 0.05,
              "batch: the family-wise significance of the drift report's step tests (with "
              "--drift_sigmas=0).");

namespace eocal_cli {
namespace {

// True when `path` is an output of an earlier batch into the output directory (its summary or
// drift report, or a shard's), which a pattern such as 'DIR/*.csv' matches on a re-run.
bool IsEarlierBatchOutput(const std::string& path) {
  if (!eocal::IsReservedBatchName(eocal::BatchNameOfPath(path))) return false;
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code error;
  return std::filesystem::equivalent(dir, FLAGS_output_dir, error);
}

// The positional arguments, with quoted glob patterns (for lists too long for the shell)
// expanded, but for the batch's own earlier outputs (a note names each); a pattern that matches
// nothing is an error.
std::vector<std::string> ObservationFiles() {
  std::vector<std::string> files;
  for (const std::string& arg : PositionalArgs()) {
    if (arg.find_first_of("*?[") == std::string::npos) {
      files.push_back(arg);
      continue;
    }
    glob_t g;
    const int rc = ::glob(arg.c_str(), 0, nullptr, &g);
    if (rc != 0) {
      if (rc != GLOB_NOMATCH) ::globfree(&g);
      throw UsageError("no file matches '" + arg + "'", "check the pattern and the directory");
    }
    const size_t before = files.size();
    for (size_t i = 0; i < g.gl_pathc; ++i) {
      if (IsEarlierBatchOutput(g.gl_pathv[i])) {
        std::fprintf(stderr,
                     "eocal: note: '%s' matches %s, a summary of an earlier batch: not a "
                     "survey\n",
                     arg.c_str(), g.gl_pathv[i]);
        continue;
      }
      files.emplace_back(g.gl_pathv[i]);
    }
    ::globfree(&g);
    if (files.size() == before)
      throw UsageError("'" + arg + "' matches only the outputs of an earlier batch",
                       "check the pattern and the directory");
  }
  return files;
}

void ParseShard(int* index, int* count) {
  const size_t slash = FLAGS_shard.find('/');
  bool ok = slash != std::string::npos;
  try {
    size_t used = 0;
    *index = ok ? std::stoi(FLAGS_shard.substr(0, slash), &used) : 0;
    ok = ok && used == slash;
    *count = ok ? std::stoi(FLAGS_shard.substr(slash + 1), &used) : 0;
    ok = ok && used == FLAGS_shard.size() - slash - 1;
  } catch (const std::exception&) {
    ok = false;
  }
  if (!ok || *count < 1 || *index < 0 || *index >= *count)
    throw UsageError("invalid --shard '" + FLAGS_shard + "'",
                     "write --shard=I/N with 0 <= I < N, e.g. --shard=$SLURM_ARRAY_TASK_ID/16");
}

std::vector<eocal::BatchSurvey> SurveysFromFlags(std::string* summary_suffix) {
  eocal::BatchSurvey defaults;
  defaults.read = ReadOptionsFromFlags();
  defaults.read.num_threads = 1;
  defaults.calibrate = CalibrateOptionsFromFlags();
  const std::vector<std::string> files = ObservationFiles();
  if (FLAGS_manifest.empty() == files.empty())
    throw UsageError(files.empty() ? "no surveys: give --manifest or observation files"
                                   : "both --manifest and observation files given",
                     "eocal batch --manifest=M.csv --output_dir=DIR, or eocal batch "
                     "--output_dir=DIR a.csv b.csv ...");
  std::vector<eocal::BatchSurvey> surveys =
      FLAGS_manifest.empty() ? eocal::BatchSurveysOfFiles(files, defaults)
                             : eocal::ReadBatchManifest(FLAGS_manifest, defaults);
  // A manifest row's method may not use a flag given for the batch.
  for (const eocal::BatchSurvey& s : surveys) {
    const std::string where =
        " (survey " + s.name +
        (FLAGS_manifest.empty() ? ""
                                : ", " + FLAGS_manifest + ":" + std::to_string(s.manifest_line)) +
        ")";
    CheckOptionFlagsTakeEffect(s.calibrate, false, where);
  }
  if (!FLAGS_shard.empty()) {
    int index = 0, count = 1;
    ParseShard(&index, &count);
    surveys = eocal::ShardOf(surveys, index, count);
    *summary_suffix = "." + std::to_string(index) + "-of-" + std::to_string(count);
  }
  return surveys;
}

}  // namespace

// The drift in brief: the flagged steps (most significant first) and the significant trends.
void PrintDrift(const eocal::DriftAnalysis& a) {
  std::fprintf(Messages(), "drift: %zu of %d steps beyond the trend by more than %.3g sigma\n",
               a.flags.size(), a.num_tests, a.critical_value);
  for (size_t i = 0; i < a.flags.size() && i < 5; ++i) {
    const eocal::DriftFlag& f = a.flags[i];
    std::fprintf(Messages(), "  %-12s %s -> %s: %+.4g %s (%.1f sigma)\n", f.parameter.c_str(),
                 f.from.c_str(), f.to.c_str(), f.difference, f.unit.c_str(), f.ratio);
  }
  for (const eocal::DriftTrend& t : a.trends)
    if (std::isfinite(t.rate_sigma) && std::abs(t.rate_per_day) > 3.0 * t.rate_sigma)
      std::fprintf(Messages(), "  trend %-6s %+.4g +- %.2g %s/day\n", t.parameter.c_str(),
                   t.rate_per_day, t.rate_sigma, t.unit.c_str());
}

int RunBatch() {
  if (FLAGS_output_dir.empty())
    throw UsageError("--output_dir is required",
                     "give the directory for the outputs (created when missing)");
  std::string suffix;
  const std::vector<eocal::BatchSurvey> surveys = SurveysFromFlags(&suffix);
  eocal::BatchOptions options;
  options.output_dir = FLAGS_output_dir;
  options.num_threads = ThreadsFromFlags();
  options.force = FLAGS_force;
  options.write_reports = FLAGS_reports;
  // One batch at a time into a directory, its summary included.
  const eocal::BatchDirectoryLock lock(FLAGS_output_dir);
  options.lock_output_dir = false;
  Progress progress("batch");
  int failed = 0;
  options.progress = [&](int done, int total) {
    progress.Update(static_cast<double>(done) / total,
                    "(" + std::to_string(done) + "/" + std::to_string(total) + " surveys)");
  };
  // The batch's own outputs are checked before any survey runs.
  const eocal::BatchOutputPaths paths = eocal::BatchOutputPathsOf(FLAGS_output_dir, suffix);
  eocal::OutputFiles outputs;
  outputs.AddInput("--manifest", FLAGS_manifest);
  outputs.AddOutput("summary CSV", paths.summary_csv);
  outputs.AddOutput("summary JSON", paths.summary_json);
  const bool labelled = std::any_of(surveys.begin(), surveys.end(),
                                    [](const eocal::BatchSurvey& s) { return !s.label.empty(); });
  eocal::DriftOptions drift;
  if (!(FLAGS_drift_sigmas >= 0.0))
    throw UsageError("--drift_sigmas must be >= 0 (got " + std::to_string(FLAGS_drift_sigmas) + ")",
                     "a step is flagged beyond this many combined sigmas; 0 (the default): the "
                     "family-wise critical value at --drift_alpha");
  if (!(FLAGS_drift_alpha > 0.0 && FLAGS_drift_alpha < 1.0))
    throw UsageError("--drift_alpha must be in (0, 1)");
  if (FlagGiven("drift_alpha") && FLAGS_drift_sigmas > 0.0)
    throw UsageError("--drift_alpha has no effect with --drift_sigmas > 0", "drop one of them");
  drift.flag_sigmas = FLAGS_drift_sigmas;
  drift.alpha = FLAGS_drift_alpha;
  if (labelled) outputs.AddOutput("drift report", paths.drift_report);
  for (const char* flag : {"summary CSV", "summary JSON", "drift report"})
    if (!outputs.PathOf(flag).empty()) eocal::RefuseLinkedBatchOutput(outputs.PathOf(flag));
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  eocal::BatchSummary summary;
  eocal::RunBatch(options, surveys, &summary);
  progress.Done();
  failed = summary.num_failed;
  outputs.StageStream("summary CSV", [&](const eocal::OutputFiles::Writer& write) {
    eocal::StreamBatchSummaryCsv(summary, write);
  });
  outputs.StageStream("summary JSON", [&](const eocal::OutputFiles::Writer& write) {
    eocal::StreamBatchSummaryJson(summary, write);
  });
  if (labelled) outputs.Stage("drift report", eocal::RenderDriftReport(summary, drift));
  outputs.Commit();
  for (const eocal::BatchRow& row : summary.rows) {
    if (row.status == eocal::BatchStatus::kFailed)
      std::fprintf(stderr, "eocal: survey %s failed: %s\n", row.name.c_str(), row.error.c_str());
    // Why an earlier result was not reused (a first run says nothing).
    if (row.status == eocal::BatchStatus::kCalibrated && row.reason != "no earlier result")
      std::fprintf(Messages(), "eocal: survey %s calibrated again: %s\n", row.name.c_str(),
                   row.reason.c_str());
  }
  std::fprintf(Messages(), "%d surveys: %d calibrated, %d up to date, %d failed, in %.2f s\n",
               static_cast<int>(summary.rows.size()), summary.num_calibrated,
               summary.num_up_to_date, failed, summary.seconds);
  if (labelled) PrintDrift(eocal::AnalyzeDrift(summary, drift));
  for (const char* flag : {"summary CSV", "summary JSON", "drift report"})
    if (!outputs.PathOf(flag).empty())
      std::fprintf(Messages(), "wrote %s\n", outputs.PathOf(flag).c_str());
  return failed > 0 ? kExitSomeSurveysFailed : 0;
}

extern const Command kBatchCommand;
const Command kBatchCommand = {
    "batch",
    "calibrate many surveys in parallel: one calibration JSON each, a summary table and a drift "
    "report",
    "  eocal batch --manifest=MANIFEST.csv --output_dir=DIR [--threads=0] [--force] [--reports]\n"
    "  eocal batch --output_dir=DIR [common flags] FILE.csv... (or a quoted pattern 'runs/*.csv')\n"
    "\n"
    "Every survey is calibrated as `eocal calibrate` would with the same flags (a manifest\n"
    "column overrides its flag for that survey); its outputs are DIR/NAME.json (and\n"
    "DIR/NAME.html with --reports). DIR/summary.csv and summary.json have one row per survey:\n"
    "parameters, sigmas, sky RMS, outliers, time, or the error. With labels (dates), drift.html\n"
    "plots every parameter against time. A survey whose outputs are newer than its inputs is\n"
    "not run again unless --force. A failed survey does not stop the others.\n"
    "Exit status: 0 every survey calibrated or up to date; 3 some surveys failed (their rows in\n"
    "the summary say why; the others are written); 1 the batch could not run; 2 a usage error.\n"
    "\n"
    "Example:\n"
    "  eocal batch --manifest=nightly.csv --output_dir=out --sigma_arcsec=3\n"
    "Example (a Slurm array job of 16 tasks, each taking every 16th survey):\n"
    "  eocal batch --manifest=all.csv --output_dir=out --shard=$SLURM_ARRAY_TASK_ID/16",
    {"manifest",
     "output_dir",
     {"threads", "Surveys calibrated in parallel (0: every core); each survey uses one thread."},
     "force",
     "reports",
     "shard",
     "drift_sigmas",
     "drift_alpha",
     "progress",
     "method",
     "format",
     "azimuth",
     "station",
     "refraction_k",
     "tpoint_south_zero",
     "residuals",
     "loss",
     "loss_scale_arcsec",
     "sigma_arcsec",
     "sigma_range_m",
     "fix",
     "use_ranges",
     "outlier_threshold",
     "refit",
     "max_iterations",
     "data_snooping",
     "w_test_alpha",
     "test_power",
     "terms",
     "harmonic_frequency",
     "paper_tolerance_deg",
     "paper_max_iterations",
     "initial_pitch_offset_deg",
     "max_input_mb",
     {"v", "Verbosity of the diagnostics on stderr (0: warnings and errors)."}},
    &RunBatch,
    "FILE...  observation files (CSV or TPOINT), instead of --manifest"};

}  // namespace eocal_cli
