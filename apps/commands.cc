// The table of subcommands.
#include "cli.h"

namespace eocal_cli {

extern const Command kCalibrateCommand;
extern const Command kCompareCommand;
extern const Command kSimulateCommand;

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {kCalibrateCommand, kCompareCommand, kSimulateCommand};
  return commands;
}

}  // namespace eocal_cli
