// Shared plumbing of the eocal subcommands: the command table, help, flag helpers.
#ifndef EOCAL_APPS_CLI_H_
#define EOCAL_APPS_CLI_H_

#include <cstdio>
#include <string>
#include <vector>

#include "eocal/error.h"
#include "eocal/output_files.h"

namespace eocal_cli {

// A usage error (a flag the subcommand does not take, an invalid flag value, a missing required
// flag, a combination that cannot be honoured): exit status 2.
class UsageError : public eocal::Error {
 public:
  using eocal::Error::Error;
};

// `eocal batch`: some surveys failed (the others were written; the summary says which).
inline constexpr int kExitSomeSurveysFailed = 3;
// `eocal calibrate`: the calibration was written but is not usable (its reasons printed; the
// JSON says "usable": false). --allow_unusable makes it 0.
inline constexpr int kExitUnusable = 4;

// A flag a subcommand reads, with its description for that subcommand (null: the flag's own
// description, without a leading "calibrate: " or "ceres: " tag).
struct FlagUse {
  FlagUse(const char* n, const char* h = nullptr) : name(n), help(h) {}  // NOLINT: implicit
  const char* name;
  const char* help;
};

struct Command {
  const char* name;
  const char* summary;
  const char* usage;           // one or more lines shown by `eocal NAME --help`
  std::vector<FlagUse> flags;  // the gflags it reads, in display order
  int (*run)();
  // Arguments that are not flags (e.g. "FILE..."), described for --help; null: none accepted.
  const char* positional = nullptr;
};

// Sets the flags of argv[first..argc) for `command`: each must be one of its flags (--name=value,
// --name value, --name / --noname for booleans). Throws UsageError naming the flag and the
// subcommand otherwise, or for a value of the wrong type.
void ParseCommandFlags(const Command& command, int argc, char** argv, int first);
// The arguments that are not flags, in order (for a command with `positional`).
const std::vector<std::string>& PositionalArgs();
// True when flag `name` was given on the command line.
bool FlagGiven(const char* name);

const std::vector<Command>& Commands();

// Prints the flags of `command` with their type, default and description.
void PrintCommandHelp(const Command& command);

// Splits a comma-separated list; empty items are dropped.
std::vector<std::string> SplitList(const std::string& text);

// A progress line on stderr ("\rLABEL: 45%"), shown when stderr is a terminal or --progress is
// set, at most five times a second; Done() ends the line.
class Progress {
 public:
  explicit Progress(std::string label);
  // `detail` is shown after the percentage ("(45/100 surveys)").
  void Update(double fraction, const std::string& detail = "");
  void Done();

 private:
  std::string label_;
  bool enabled_;
  bool shown_ = false;
  double last_ = -1.0;
};

// What the program is doing ("reading survey.csv"), for the out-of-memory message.
void SetActivity(const std::string& activity);
const std::string& Activity();

// " (did you mean X?)" for the candidate nearest to `word` by edit distance, when it is near
// enough to be a typo (at most 2 edits, or a third of the word); "" otherwise. `prefix` is put
// before the candidate ("--" for flags).
std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates,
                       const std::string& prefix = "");

// Reports an error (and its hint) on stderr in the program's style; returns the exit code 1.
int ReportError(const std::string& message);

// Where a command prints its messages (its summary, "wrote ..."): standard output, or standard
// error once the command's outputs include standard output (KeepMessagesOffStandardOutput), so
// that `--output=-` pipes only the file's bytes.
std::FILE* Messages();
void KeepMessagesOffStandardOutput(const eocal::OutputFiles& outputs);

}  // namespace eocal_cli

#endif  // EOCAL_APPS_CLI_H_
