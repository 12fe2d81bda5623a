// Many surveys in one run: `eocal batch` and analysis tools that calibrate a site's trackers,
// nightly pointing runs or a drift series (docs/batch.md).
//
//   std::vector<BatchSurvey> surveys = ReadBatchManifest("manifest.csv", defaults);
//   BatchOptions options;                  // output directory, threads, --force, reports
//   BatchSummary summary;                  // one row per survey, in manifest order
//   RunBatch(options, surveys, &summary);  // a failed survey is a row with its error
//   WriteFileAtomically("summary.csv", FormatBatchSummaryCsv(summary));
//
// Surveys run in parallel on a pool of threads, each survey's solve on one thread. A survey that
// fails (a missing file, a bad number, a degenerate geometry) never stops the others: its row
// carries the error with its file, line and column.
#ifndef EOCAL_BATCH_H_
#define EOCAL_BATCH_H_

#include <array>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "eocal/calibrate.h"
#include "eocal/parameters.h"
#include "eocal/read_observations.h"

namespace eocal {

// One survey of a batch: where its observations are and how to calibrate them.
struct BatchSurvey {
  // Unique within the batch: the outputs are NAME.json (and NAME.html) in the output directory.
  std::string name;
  std::string observations_path;
  // A date or time (ISO 8601: 2026-12-13, 2026-12-13T21:05:00Z, ...), or empty. Surveys with
  // labels are ordered by label in the drift report.
  std::string label;
  ReadObservationsOptions read;
  CalibrateOptions calibrate;
  int manifest_line = 0;  // the manifest line it came from (0: not from a manifest)
};

// The manifest CSV (docs/batch.md): a header of column names, one survey per line. Required:
// observations (a path; relative paths are relative to the manifest's directory). Optional, each
// overriding `defaults` when not empty, with the values of the CLI flags of the same names: name
// (default: the file name without its extension), label, format, azimuth, station ("LAT,LON,H",
// quoted), refraction_k, tpoint_south_zero, exclude, method, loss, loss_scale_arcsec,
// sigma_arcsec, sigma_range_m, use_ranges, terms and fix (comma lists, quoted), outlier_threshold,
// refit, max_iterations, data_snooping, w_test_alpha. An unknown column, an invalid value or a
// repeated name is an error with the manifest's file, line and column (the batch does not start).
std::vector<BatchSurvey> ReadBatchManifest(const std::string& path, const BatchSurvey& defaults);
// The same on the manifest's text; `path` names it in messages and its directory is that of the
// relative paths.
std::vector<BatchSurvey> ParseBatchManifest(const std::string& text, const std::string& path,
                                            const BatchSurvey& defaults);

// Surveys for a list of observation files with common options: `defaults` with the path and
// the name (the file name without its extension; two files of the same name are an error).
std::vector<BatchSurvey> BatchSurveysOfFiles(const std::vector<std::string>& paths,
                                             const BatchSurvey& defaults);

// The survey name of an observations path: its file name without the directory and extension.
std::string BatchNameOfPath(const std::string& path);

// The batch's own outputs in `output_dir`, beside the surveys' NAME.json: summary{suffix}.csv
// and .json, and drift{suffix}.html (`suffix` ".I-of-N" for shard I of N, else empty).
struct BatchOutputPaths {
  std::string summary_csv, summary_json, drift_report;
};
BatchOutputPaths BatchOutputPathsOf(const std::string& output_dir, const std::string& suffix);

// True for the names of those outputs, which no survey may have: "summary" and "drift", alone or
// followed by a shard's ".I-of-N". (RunBatch() and the manifest reject them; `eocal batch` leaves
// its own earlier summaries out of the files a pattern matches.)
bool IsReservedBatchName(const std::string& name);

// The surveys of shard `index` of `count` (index in [0, count)): every count-th survey, starting
// at `index`, for array jobs (Slurm's SLURM_ARRAY_TASK_ID).
std::vector<BatchSurvey> ShardOf(const std::vector<BatchSurvey>& surveys, int index, int count);

struct BatchOptions {
  std::string output_dir;  // must exist; the calibrations and reports are written here
  int num_threads = 1;     // surveys in parallel (each survey's solve uses one thread)
  // Calibrate every survey; otherwise a survey whose NAME.json was made from the same input (its
  // path, size and content hash), with the same reading and calibration options, by this eocal
  // version (and whose report exists, with write_reports) is not run again: its row is read from
  // its JSON (docs/batch.md, "Up to date").
  bool force = false;
  bool write_reports = false;  // NAME.html beside NAME.json
  // Hold DIR/.eocal-batch.lock (BatchDirectoryLock) during the run, so that a second batch into
  // the same directory fails instead of mixing its results with this one's. False when the caller
  // holds the lock itself (the eocal command: across its summary too).
  bool lock_output_dir = true;
  // Called after each survey (from the worker threads, one call at a time) with the number done.
  std::function<void(int done, int total)> progress;
};

enum class BatchStatus {
  kCalibrated,  // "calibrated"
  kUpToDate,    // "up_to_date": made from the same input and options, not run again
  kFailed,      // "failed": `error` says why
};
const char* BatchStatusName(BatchStatus status);

// One survey's line of the summary.
struct BatchRow {
  std::string name, label, observations_path;
  std::string output_path;  // the calibration JSON (empty when failed)
  BatchStatus status = BatchStatus::kFailed;
  std::string error;  // failed: "file:line:column: what (hint)"
  // Why it was calibrated rather than found up to date ("no earlier result", "the input
  // changed", "the options changed: loss cauchy -> huber", "--force", ...); empty when up to date.
  std::string reason;
  std::string method;
  int num_observations = 0;
  int num_outliers = 0;
  bool converged = false;
  bool usable = false;  // the estimator's verdict (CalibrateSummary::usable)
  double sky_rms_arcsec = 0.0;
  double seconds = 0.0;  // wall time of reading, estimating and writing
  // The 7 parameters in ParameterIndex order and units (deg, length unit), and their sigmas.
  std::array<double, kNumParameters> parameters{};
  std::array<ParameterSigma, kNumParameters> sigma;
  std::vector<TermEstimate> terms;  // every fitted term
};

struct BatchSummary {
  std::vector<BatchRow> rows;  // in the order of the surveys
  int num_calibrated = 0, num_up_to_date = 0, num_failed = 0;
  double seconds = 0.0;
};

// A name the batch derives itself (NAME.json, NAME.html, summary.csv, ...) is never written through
// a symlink, which the batch did not make: throws eocal::Error naming it when `path` is one.
void RefuseLinkedBatchOutput(const std::string& path);

// An advisory lock on a batch's output directory: the file DIR/.eocal-batch.lock (created, never
// through a symlink) locked with flock() while the object lives. Throws eocal::Error when another
// process holds it ("another eocal batch is writing into DIR"), or the file cannot be made.
class BatchDirectoryLock {
 public:
  explicit BatchDirectoryLock(const std::string& output_dir);
  ~BatchDirectoryLock();
  BatchDirectoryLock(const BatchDirectoryLock&) = delete;
  BatchDirectoryLock& operator=(const BatchDirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Calibrates every survey, writing NAME.json (and NAME.html) atomically into the output
// directory. Throws eocal::Error only for a problem of the batch itself (a missing output
// directory, repeated names); a survey's failure is its row.
void RunBatch(const BatchOptions& options, const std::vector<BatchSurvey>& surveys,
              BatchSummary* summary);

// The summary as CSV: one row per survey, columns name, label, status, observations, output,
// method, num_observations, num_outliers, converged, usable, sky_rms_arcsec, seconds, then each
// parameter and its sigma (roll_deg, sigma_roll_deg, ..., tx, sigma_tx, ...), each term and its
// sigma (CA_arcsec, sigma_CA_arcsec, ..., RS_ppm, sigma_RS_ppm; empty when not fitted), error.
std::string FormatBatchSummaryCsv(const BatchSummary& summary);
// The same as JSON: {"num_calibrated", "num_up_to_date", "num_failed", "seconds", "surveys":
// [...]}.
std::string FormatBatchSummaryJson(const BatchSummary& summary);
// Both in pieces, row by row, to `sink` (for OutputFiles::StageStream: nothing of the whole
// table is held in memory).
void StreamBatchSummaryCsv(const BatchSummary& summary,
                           const std::function<void(std::string_view)>& sink);
void StreamBatchSummaryJson(const BatchSummary& summary,
                            const std::function<void(std::string_view)>& sink);

// The drift of a calibration series (docs/batch.md, "Drift"): for every parameter and fitted
// term of the labelled, successful surveys, a linear trend against time (weighted least squares,
// rate per day with its sigma), and the steps between consecutive calibrations beyond the trend
// (the step minus the trend's over the interval, against the combined sigma sqrt(s1^2 + s2^2)),
// tested family-wise: a step is flagged beyond the two-sided critical value of `alpha` over all
// the steps tested (Sidak), or beyond flag_sigmas when that is > 0. Angles in arcsec, lengths in
// the survey's length unit.
struct DriftOptions {
  double alpha = 0.05;       // family-wise, over every step of every quantity
  double flag_sigmas = 0.0;  // > 0: a fixed threshold instead
  std::string title = "eocal drift report";
};
// A linear trend of one quantity: value = mean + rate (t - t_mean), t in days.
struct DriftTrend {
  std::string parameter, unit;  // vocabulary name; display unit (arcsec, m, ppm)
  int num_calibrations = 0;     // with a sigma
  double mean = 0.0;            // weighted, display unit
  double rate_per_day = 0.0, rate_sigma = std::nan("");  // display unit per day
  double reduced_chi_square = std::nan("");              // of the points about the trend
};
// A step between consecutive labelled calibrations beyond the critical value.
struct DriftFlag {
  std::string parameter;                          // vocabulary name ("roll", "CA")
  std::string from, to;                           // the two labels
  std::string unit;                               // display unit
  double difference = 0.0, combined_sigma = 0.0;  // the step beyond the trend; display unit
  double ratio = 0.0;                             // |difference| / combined_sigma
};
struct DriftAnalysis {
  std::vector<DriftTrend> trends;
  std::vector<DriftFlag> flags;         // by ratio, largest first
  int num_tests = 0;                    // steps tested
  double critical_value = 0.0;          // in combined sigmas
  std::vector<const BatchRow*> failed;  // the surveys left out (status failed)
};
DriftAnalysis AnalyzeDrift(const BatchSummary& summary, const DriftOptions& options);
// AnalyzeDrift(...).flags.
std::vector<DriftFlag> FindDrift(const BatchSummary& summary, const DriftOptions& options);
std::string RenderDriftReport(const BatchSummary& summary, const DriftOptions& options);

}  // namespace eocal

#endif  // EOCAL_BATCH_H_
