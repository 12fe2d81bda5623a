// Running a batch of surveys on a pool of threads (batch.h).
#include "eocal/batch.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <new>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "base/parallel.h"
#include "batch/batch_internal.h"
#include "eocal/calibrate_options.h"
#include "eocal/calibration_json.h"
#include "eocal/error.h"
#include "eocal/output_files.h"
#include "eocal/report.h"
#include "eocal/version.h"
#include "io/file_text.h"

namespace eocal {

std::string BatchNameOfPath(const std::string& path) {
  const size_t slash = path.rfind('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = name.rfind('.');
  if (dot != std::string::npos && dot > 0) name.resize(dot);
  return name;
}

namespace internal {

void CheckBatchName(const std::string& name) {
  bool ok = !name.empty() && name.front() != '.';
  for (char c : name)
    ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' ||
                c == '+');
  if (!ok)
    throw Error("'" + name + "' cannot name the survey's output files",
                "use letters, digits, '.', '_', '-' and '+' (not starting with '.')");
  if (IsReservedBatchName(name))
    throw Error("a survey cannot be named '" + name +
                    "': the batch writes its own summary (summary.csv, .json) and drift report "
                    "(drift.html) beside the surveys' NAME.json",
                "rename its file, or list the surveys in a manifest with a name column");
}

}  // namespace internal

BatchOutputPaths BatchOutputPathsOf(const std::string& output_dir, const std::string& suffix) {
  const std::string dir = output_dir + "/";
  return {dir + "summary" + suffix + ".csv", dir + "summary" + suffix + ".json",
          dir + "drift" + suffix + ".html"};
}

bool IsReservedBatchName(const std::string& name) {
  for (const std::string_view stem : {"summary", "drift"}) {
    if (name.compare(0, stem.size(), stem) != 0) continue;
    std::string_view rest = std::string_view(name).substr(stem.size());
    if (rest.empty()) return true;
    // A shard's ".I-of-N".
    auto digits = [&rest] {
      size_t k = 0;
      while (k < rest.size() && std::isdigit(static_cast<unsigned char>(rest[k]))) ++k;
      rest.remove_prefix(k);
      return k > 0;
    };
    if (rest.front() != '.') continue;
    rest.remove_prefix(1);
    if (!digits() || rest.substr(0, 4) != "-of-") continue;
    rest.remove_prefix(4);
    if (digits() && rest.empty()) return true;
  }
  return false;
}

const char* BatchStatusName(BatchStatus status) {
  switch (status) {
    case BatchStatus::kCalibrated:
      return "calibrated";
    case BatchStatus::kUpToDate:
      return "up_to_date";
    case BatchStatus::kFailed:
      return "failed";
  }
  return "?";
}

namespace {

struct SurveyPaths {
  std::string json, report;
};

SurveyPaths PathsOf(const BatchOptions& options, const BatchSurvey& survey) {
  const std::string base = options.output_dir + "/" + survey.name;
  return {base + ".json", options.write_reports ? base + ".html" : ""};
}

bool Exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// The options a survey is calibrated with in a batch: one thread, the residuals for a report.
CalibrateOptions EffectiveOptions(const BatchOptions& options, const BatchSurvey& survey) {
  CalibrateOptions calibrate = survey.calibrate;
  calibrate.refine.num_threads = 1;  // the surveys are the parallelism
  if (options.write_reports) calibrate.include_residuals = true;
  return calibrate;
}

std::string FormatPosition(const GeodeticPosition& p) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%.17g,%.17g,%.17g", p.lat_deg, p.lon_deg, p.h_m);
  return buf;
}

// The reading options as text (CalibrationRecord::InputIdentity::read_options).
std::vector<std::pair<std::string, std::string>> ReadOptionValues(
    const ReadObservationsOptions& read) {
  std::string exclude;
  for (const std::string& id : read.exclude) exclude += (exclude.empty() ? "" : ",") + id;
  char k[32];
  std::snprintf(k, sizeof(k), "%.17g", read.refraction_k);
  return {{"format", ObservationFormatName(read.format)},
          {"azimuth", AzimuthConventionName(read.convention)},
          {"station", read.station ? FormatPosition(*read.station) : ""},
          {"refraction_k", k},
          {"tpoint_south_zero", read.tpoint_south_zero ? "true" : "false"},
          {"exclude", exclude}};
}

// FNV-1a 64 of the file's bytes, in 16 hexadecimal digits; *size its size.
std::string ContentHash(const std::string& path, uint64_t* size) {
  const FileText text = ReadFileText(path);
  const std::string_view bytes = text.view();
  uint64_t h = 14695981039346656037ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  *size = bytes.size();
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

CalibrationRecord::InputIdentity IdentityOf(const BatchSurvey& survey) {
  // A survey is read twice (its identity, then its data), and a FIFO without a writer would block
  // the whole batch: only regular files (and what links to one).
  struct stat st;
  if (::stat(survey.observations_path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw Error(
        SourceLocation{survey.observations_path, 0, 0},
        S_ISDIR(st.st_mode) ? "is a directory" : "is not a regular file (a FIFO, socket or device)",
        "a batch reads each survey from a file: save it to one first");
  CalibrationRecord::InputIdentity id;
  id.path = survey.observations_path;
  id.fnv1a64 = ContentHash(survey.observations_path, &id.size);
  id.read_options = ReadOptionValues(survey.read);
  return id;
}

// The first difference of two lists of (name, value), as "name a -> b", or "".
std::string FirstDifference(const std::vector<std::pair<std::string, std::string>>& was,
                            const std::vector<std::pair<std::string, std::string>>& now) {
  auto value = [](const std::vector<std::pair<std::string, std::string>>& list,
                  const std::string& name) -> std::string {
    for (const auto& [n, v] : list)
      if (n == name) return v;
    return "(none)";
  };
  for (const auto* list : {&now, &was})
    for (const auto& [name, v] : *list)
      if (value(was, name) != value(now, name))
        return name + " " + value(was, name) + " -> " + value(now, name);
  return "";
}

// Why the survey's earlier result cannot be reused ("" when it can); `existing` is its NAME.json
// when that parses.
std::string WhyNotUpToDate(const BatchOptions& options, const BatchSurvey& survey,
                           const SurveyPaths& paths,
                           const std::optional<CalibrationRecord>& existing,
                           const CalibrationRecord::InputIdentity& input) {
  if (options.force) return "--force";
  if (!Exists(paths.json)) return "no earlier result";
  if (!existing) return "the earlier " + paths.json + " is not a calibration";
  if (!paths.report.empty() && !Exists(paths.report)) return "no report yet";
  if (existing->eocal_version != kVersion)
    return "the earlier result is of eocal " + existing->eocal_version + ", this is " + kVersion;
  if (!existing->input) return "the earlier result does not record its input";
  const CalibrationRecord::InputIdentity& was = *existing->input;
  if (was.path != input.path)
    return "the survey's file is now " + input.path + " (was " + was.path + ")";
  if (was.size != input.size || was.fnv1a64 != input.fnv1a64) return "the input file changed";
  const std::string read = FirstDifference(was.read_options, input.read_options);
  if (!read.empty()) return "a reading option changed: " + read;
  const std::string opts = FirstDifference(
      existing->options, RecordedCalibrateOptions(EffectiveOptions(options, survey)));
  if (!opts.empty()) return "an option changed: " + opts;
  return "";
}

void FillFromRecord(const CalibrationRecord& record, BatchRow* row) {
  row->method = record.method;
  row->num_observations = record.num_observations;
  row->sky_rms_arcsec = record.sky_rms_arcsec;
  const Eigen::Matrix<double, kNumParameters, 1> p = record.calibration.ParameterVector();
  for (int k = 0; k < kNumParameters; ++k) row->parameters[k] = p[k];
  if (record.has_sigma) row->sigma = record.sigma;
  row->terms = record.terms;
  row->converged = record.refinement   ? record.refinement->summary.converged
                   : record.paper_flow ? record.paper_flow->converged
                                       : true;
  row->num_outliers = record.refinement ? record.refinement->summary.num_outliers : 0;
}

// The calibration, written with its report, or an exception.
void Calibrate(const BatchOptions& options, const BatchSurvey& survey, const SurveyPaths& paths,
               CalibrationRecord::InputIdentity input, BatchRow* row) {
  ObservationSet set = ReadObservations(survey.observations_path, survey.read);
  const CalibrateOptions calibrate = EffectiveOptions(options, survey);
  // Angles only: the ranges dropped once, not copied away by the refinement.
  if (calibrate.method == Method::kCeres && !calibrate.refine.use_ranges) set.DropGimbalRanges();
  CalibrationRecord record;
  CalibrateSummary summary;
  eocal::Calibrate(calibrate, set, &record, &summary);
  record.input = std::move(input);
  OutputFiles outputs;
  outputs.set_sync(false);  // RunBatch() flushes every output at once
  outputs.AddInput("observations", survey.observations_path);
  outputs.AddOutput("calibration", paths.json);
  outputs.AddOutput("report", paths.report);
  outputs.Check();
  outputs.StageStream("calibration", [&](const OutputFiles::Writer& write) {
    StreamCalibrationJson(record, write, survey.calibrate.include_residuals);
  });
  if (!paths.report.empty()) {
    ReportOptions ro;
    ro.title = "eocal calibration report: " + survey.name;
    ro.observations_path = survey.observations_path;
    ro.created = survey.label;
    outputs.Stage("report", RenderHtmlReport(record, set, record.iterations, ro));
  }
  outputs.Commit();
  FillFromRecord(record, row);
  row->usable = summary.usable;
  row->output_path = paths.json;
  row->status = BatchStatus::kCalibrated;
}

// "file:line:column: what (hint: ...)" on one line.
std::string OneLine(const std::string& text) {
  std::string out = text;
  const std::string sep = "\n  hint: ";
  const size_t at = out.find(sep);
  if (at != std::string::npos)
    out = out.substr(0, at) + " (hint: " + out.substr(at + sep.size()) + ")";
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return out;
}

BatchRow RunSurvey(const BatchOptions& options, const BatchSurvey& survey) {
  const auto start = std::chrono::steady_clock::now();
  BatchRow row;
  row.name = survey.name;
  row.label = survey.label;
  row.observations_path = survey.observations_path;
  row.method = MethodName(survey.calibrate.method);
  const SurveyPaths paths = PathsOf(options, survey);
  try {
    std::optional<CalibrationRecord> existing;
    if (!options.force && Exists(paths.json)) {
      try {
        existing = ReadCalibrationJson(paths.json);
      } catch (const Error&) {
        // Not a calibration (e.g. cut short by a crash before the batch flushed it): redo it.
      }
    }
    CalibrationRecord::InputIdentity input = IdentityOf(survey);
    row.reason = WhyNotUpToDate(options, survey, paths, existing, input);
    if (row.reason.empty()) {
      const CalibrationRecord& record = *existing;
      FillFromRecord(record, &row);
      // The file's verdict, as the run that wrote it gave it (one verdict, not recomputed).
      row.usable = record.usable;
      row.output_path = paths.json;
      row.status = BatchStatus::kUpToDate;
    } else {
      Calibrate(options, survey, paths, std::move(input), &row);
    }
  } catch (const std::bad_alloc&) {
    row.status = BatchStatus::kFailed;
    row.error = "out of memory calibrating " + survey.observations_path;
  } catch (const std::exception& e) {  // eocal::Error above all: file:line:column and the hint
    row.status = BatchStatus::kFailed;
    row.error = OneLine(e.what());
  }
  row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return row;
}

// The output directory, created with its parents when missing (as mkdir -p), and checked.
void CheckOutputDirectory(const std::string& dir) {
  struct stat st;
  if (dir.empty()) throw Error("no output directory given", "give the directory for the outputs");
  if (::stat(dir.c_str(), &st) != 0 && errno == ENOENT) {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error)
      throw Error("cannot create the output directory " + dir + ": " + error.message(),
                  "give a directory that can be created, or create it first");
  }
  if (::stat(dir.c_str(), &st) != 0)
    throw Error("the output directory " + dir + " cannot be used: " + std::strerror(errno),
                "give a directory for the outputs");
  if (!S_ISDIR(st.st_mode))
    throw Error("the output directory " + dir + " is not a directory (" +
                    (S_ISCHR(st.st_mode)   ? "a device"
                     : S_ISREG(st.st_mode) ? "a file"
                                           : "not a directory") +
                    ")",
                "give a directory for the outputs");
  if (::access(dir.c_str(), W_OK) != 0)
    throw Error("the output directory " + dir + " is not writable", "check its permissions");
}

}  // namespace

void RefuseLinkedBatchOutput(const std::string& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode))
    throw Error(path +
                    " is a symlink, which the batch did not make: its outputs are never written "
                    "through one",
                "remove the link, or give another --output_dir");
}

namespace {

// Before any survey runs: no output of the batch is a link it did not make, or the same file as
// an input of the batch (another survey's observations, through a hard link).
void CheckOutputsAgainstInputs(const BatchOptions& options,
                               const std::vector<BatchSurvey>& surveys) {
  struct Id {
    dev_t dev;
    ino_t ino;
  };
  std::vector<std::pair<Id, std::string>> inputs;
  for (const BatchSurvey& s : surveys) {
    struct stat st;
    if (::stat(s.observations_path.c_str(), &st) == 0)
      inputs.push_back({{st.st_dev, st.st_ino}, s.observations_path});
  }
  for (const BatchSurvey& s : surveys) {
    const SurveyPaths paths = PathsOf(options, s);
    for (const std::string& out : {paths.json, paths.report}) {
      if (out.empty()) continue;
      RefuseLinkedBatchOutput(out);
      struct stat st;
      if (::stat(out.c_str(), &st) != 0) continue;
      for (const auto& [id, path] : inputs)
        if (id.dev == st.st_dev && id.ino == st.st_ino)
          throw Error(
              out + ", an output of survey " + s.name + ", is the same file as " + path +
                  ", an input of the batch",
              "an output never replaces an input: remove " + out + " or give another --output_dir");
    }
  }
}

// The temporary files (NAME.json.tmp.XXXXXX, ...) that a batch killed before it could remove them
// left beside its outputs: removed by the next batch into the directory, which holds its lock.
void RemoveStaleTemporaries(const BatchOptions& options, const std::vector<BatchSurvey>& surveys) {
  std::set<std::string> derived = {"summary.csv", "summary.json", "drift.html"};
  for (const BatchSurvey& s : surveys) derived.insert({s.name + ".json", s.name + ".html"});
  DIR* d = ::opendir(options.output_dir.c_str());
  if (d == nullptr) return;
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    const size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || name.size() != at + 5 + 6) continue;
    const std::string base = name.substr(0, at);
    // A shard's summary.I-of-N.csv is derived too.
    if (derived.count(base) || base.rfind("summary.", 0) == 0 || base.rfind("drift.", 0) == 0)
      stale.push_back(options.output_dir + "/" + name);
  }
  ::closedir(d);
  for (const std::string& path : stale) ::unlink(path.c_str());
}

}  // namespace

BatchDirectoryLock::BatchDirectoryLock(const std::string& output_dir) {
  CheckOutputDirectory(output_dir);
  const std::string path = output_dir + "/.eocal-batch.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd_ < 0)
    throw Error(path + ": cannot create the batch's lock file: " + std::strerror(errno),
                errno == ELOOP ? "it is a symlink: remove it (the batch makes its own)"
                               : "check the output directory's permissions");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw Error("another eocal batch is writing into " + output_dir + " (it holds " + path + ")",
                  "wait for it to finish, or give this batch another --output_dir");
    throw Error(path + ": cannot lock: " + std::strerror(err));
  }
}

BatchDirectoryLock::~BatchDirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

void RunBatch(const BatchOptions& options, const std::vector<BatchSurvey>& surveys,
              BatchSummary* summary) {
  CheckOutputDirectory(options.output_dir);
  std::optional<BatchDirectoryLock> lock;
  if (options.lock_output_dir) lock.emplace(options.output_dir);
  CheckOutputsAgainstInputs(options, surveys);
  RemoveStaleTemporaries(options, surveys);
  std::set<std::string> names;
  for (const BatchSurvey& s : surveys) {
    internal::CheckBatchName(s.name);
    if (!names.insert(s.name).second)
      throw Error("two surveys are named '" + s.name + "'", "give each survey its own name");
  }
  const auto start = std::chrono::steady_clock::now();
  *summary = BatchSummary{};
  summary->rows.resize(surveys.size());
  std::mutex progress_mutex;
  int done = 0;
  internal::ParallelForEachIndex(static_cast<int>(surveys.size()), options.num_threads, [&](int i) {
    summary->rows[i] = RunSurvey(options, surveys[i]);
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (options.progress) options.progress(done, static_cast<int>(surveys.size()));
  });
  // The calibrations are on the disk before the batch reports them (one flush for all of them).
  SyncFileSystemOf(options.output_dir);
  for (const BatchRow& row : summary->rows) {
    summary->num_calibrated += row.status == BatchStatus::kCalibrated;
    summary->num_up_to_date += row.status == BatchStatus::kUpToDate;
    summary->num_failed += row.status == BatchStatus::kFailed;
  }
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace eocal
