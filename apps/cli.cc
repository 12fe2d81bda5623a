#include "cli.h"

#include <gflags/gflags.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <utility>

DEFINE_bool(progress, false,
            "Show a progress indication on stderr (default: only when stderr is a terminal).");

namespace eocal_cli {

void PrintCommandHelp(const Command& command) {
  std::printf("eocal %s: %s\n\nUsage:\n%s\n\nFlags:\n", command.name, command.summary,
              command.usage);
  for (const char* name : command.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(name, &info)) continue;
    std::string def = info.default_value;
    if (info.type == "string") def = "\"" + def + "\"";
    std::printf("  --%s (%s, default %s)\n", info.name.c_str(), info.type.c_str(), def.c_str());
    // Wrap the description at ~92 columns, indented.
    const std::string& d = info.description;
    size_t pos = 0;
    while (pos < d.size()) {
      size_t len = std::min<size_t>(88, d.size() - pos);
      if (pos + len < d.size()) {
        const size_t space = d.rfind(' ', pos + len);
        if (space != std::string::npos && space > pos) len = space - pos;
      }
      std::printf("      %s\n", d.substr(pos, len).c_str());
      pos += len;
      while (pos < d.size() && d[pos] == ' ') ++pos;
    }
  }
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    std::string item = text.substr(start, comma - start);
    while (!item.empty() && item.front() == ' ') item.erase(item.begin());
    while (!item.empty() && item.back() == ' ') item.pop_back();
    if (!item.empty()) out.push_back(item);
    start = comma + 1;
  }
  return out;
}

Progress::Progress(std::string label)
    : label_(std::move(label)), enabled_(FLAGS_progress || isatty(2)) {}

void Progress::Update(double fraction) {
  if (!enabled_) return;
  using Clock = std::chrono::steady_clock;
  const double now = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  if (now - last_ < 0.2) return;
  last_ = now;
  shown_ = true;
  std::fprintf(stderr, "\r%s: %3.0f%%", label_.c_str(), 100.0 * fraction);
  std::fflush(stderr);
}

void Progress::Done() {
  if (shown_) std::fprintf(stderr, "\r%s: done\n", label_.c_str());
  shown_ = false;
}

namespace {
std::string& ActivityText() {
  static std::string activity;
  return activity;
}
}  // namespace

void SetActivity(const std::string& activity) { ActivityText() = activity; }
const std::string& Activity() { return ActivityText(); }

int ReportError(const std::string& message) {
  std::fprintf(stderr, "eocal: error: %s\n", message.c_str());
  return 1;
}

}  // namespace eocal_cli
