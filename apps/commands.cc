// The table of subcommands.
#include "cli.h"

namespace eocal_cli {

extern const Command kCalibrateCommand;
extern const Command kCompareCommand;
extern const Command kSimulateCommand;
extern const Command kApplyCommand;
extern const Command kBatchCommand;
extern const Command kPlanCommand;
extern const Command kAdjustCommand;

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {kCalibrateCommand, kCompareCommand,
                                                kSimulateCommand,  kApplyCommand,
                                                kBatchCommand,     kPlanCommand,
                                                kAdjustCommand};
  return commands;
}

}  // namespace eocal_cli
