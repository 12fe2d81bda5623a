// eocal: calibration of ground electro-optical tracking systems. `eocal help` lists the
// subcommands; `eocal SUBCOMMAND --help` shows a subcommand's flags.
#include <gflags/gflags.h>
#include <glog/logging.h>
#include <signal.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "cli.h"
#include "eocal/error.h"
#include "eocal/output_files.h"
#include "eocal/version.h"

namespace {

std::vector<std::string> CommandNames() {
  std::vector<std::string> names = {"help"};
  for (const eocal_cli::Command& c : eocal_cli::Commands()) names.push_back(c.name);
  return names;
}

void PrintOverview() {
  std::printf(
      "eocal: calibrate the gimbal-to-local transform of an electro-optical tracker\n"
      "(rotation, sensor offset, pitch offset) from surveyed reference targets.\n\n"
      "Usage: eocal SUBCOMMAND [--flag=value ...]\n\nSubcommands:\n");
  for (const eocal_cli::Command& c : eocal_cli::Commands())
    std::printf("  %-10s %s\n", c.name, c.summary);
  std::printf(
      "  %-10s %s\n\n"
      "Run `eocal SUBCOMMAND --help` for a subcommand's flags, units and defaults.\n"
      "Formats and conventions: docs/formats.md and docs/model.md.\n",
      "help", "this overview; `eocal help SUBCOMMAND` shows a subcommand's flags");
}

// The command's own signal handling (the library installs none): SIGINT, SIGTERM and SIGHUP remove
// the temporary files of the outputs being written, then end the process by the signal as its
// default would. A signal the parent ignores (nohup) stays ignored.
extern "C" void RemoveTemporariesAndReraise(int sig) {
  eocal::RemoveTemporaryOutputs();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

int g_signal_after_stage = 0;
void RaiseAfterStage(const std::string&) { ::raise(g_signal_after_stage); }

void InstallSignalCleanup() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old;
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    struct sigaction sa;
    std::memset(&sa, 0, sizeof(sa));
    sa.sa_handler = RemoveTemporariesAndReraise;
    sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, nullptr);
  }
  // Fault injection for the tests: EOCAL_TEST_SIGNAL_AFTER_STAGE=N raises signal N once a
  // temporary file is complete (the handler must remove it; the target stays untouched).
  if (const char* sig = std::getenv("EOCAL_TEST_SIGNAL_AFTER_STAGE")) {
    g_signal_after_stage = std::atoi(sig);
    eocal::SetStagedOutputObserver(&RaiseAfterStage);
  }
}

const eocal_cli::Command* Find(const std::string& name) {
  for (const eocal_cli::Command& c : eocal_cli::Commands())
    if (name == c.name) return &c;
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  InstallSignalCleanup();
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    PrintOverview();
    return argc < 2 ? 2 : 0;
  }
  const std::string sub = argv[1];
  if (sub == "help") {
    if (argc >= 3) {
      const eocal_cli::Command* c = Find(argv[2]);
      if (!c) {
        eocal_cli::ReportError(std::string("unknown subcommand '") + argv[2] + "'" +
                               eocal_cli::DidYouMean(argv[2], CommandNames()) +
                               "; run `eocal help`");
        return 2;
      }
      eocal_cli::PrintCommandHelp(*c);
      return 0;
    }
    PrintOverview();
    return 0;
  }
  if (sub == "--version" || sub == "version") {
    std::printf("eocal %s\n", eocal::kVersion);
    return 0;
  }
  const eocal_cli::Command* command = Find(sub);
  if (!command) {
    eocal_cli::ReportError("unknown subcommand '" + sub + "'" +
                           eocal_cli::DidYouMean(sub, CommandNames()) +
                           "; run `eocal help` for the list");
    return 2;
  }
  for (int i = 2; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0 ||
        std::strcmp(argv[i], "-help") == 0) {
      eocal_cli::PrintCommandHelp(*command);
      return 0;
    }
  }
  try {
    eocal_cli::ParseCommandFlags(*command, argc, argv, 2);
  } catch (const eocal::Error& e) {
    eocal_cli::ReportError(e.what());
    return 2;
  }
  FLAGS_logtostderr = true;
  // Quiet by default (warnings and errors only); --v=1 (or more) shows the diagnostics.
  if (gflags::GetCommandLineFlagInfoOrDie("minloglevel").is_default)
    FLAGS_minloglevel = FLAGS_v > 0 ? 0 : 1;
  google::InitGoogleLogging(argv[0]);
  try {
    const int code = command->run();
    // Everything printed must have reached standard output (e.g. not a full disk or /dev/full).
    if (std::fflush(stdout) != 0 || std::ferror(stdout))
      return eocal_cli::ReportError(std::string("cannot write to standard output: ") +
                                    std::strerror(errno));
    return code;
  } catch (const eocal_cli::UsageError& e) {
    eocal_cli::ReportError(e.what());
    return 2;
  } catch (const eocal::Error& e) {
    return eocal_cli::ReportError(e.what());
  } catch (const std::bad_alloc&) {
    const std::string& activity = eocal_cli::Activity();
    return eocal_cli::ReportError(
        "out of memory " + (activity.empty() ? "during `eocal " + sub + "`" : "while " + activity) +
        ": the input is too large for this machine\nhint: split the survey, or lower "
        "--max_input_mb to fail early");
  } catch (const std::exception& e) {
    return eocal_cli::ReportError(std::string("unexpected failure: ") + e.what());
  }
}
