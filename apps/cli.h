// Shared plumbing of the eocal subcommands: the command table, help, flag helpers.
#ifndef EOCAL_APPS_CLI_H_
#define EOCAL_APPS_CLI_H_

#include <string>
#include <vector>

namespace eocal_cli {

struct Command {
  const char* name;
  const char* summary;
  const char* usage;               // one or more lines shown by `eocal NAME --help`
  std::vector<const char*> flags;  // the gflags it reads, in display order
  int (*run)();
};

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
  void Update(double fraction);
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

// Reports an error (and its hint) on stderr in the program's style; returns the exit code 1.
int ReportError(const std::string& message);

}  // namespace eocal_cli

#endif  // EOCAL_APPS_CLI_H_
