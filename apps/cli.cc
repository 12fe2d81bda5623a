#include "cli.h"

#include <gflags/gflags.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>

DEFINE_bool(progress, false,
            "Show a progress indication on stderr (default: only when stderr is a terminal).");

namespace eocal_cli {

std::string DidYouMean(const std::string& word, const std::vector<std::string>& candidates,
                       const std::string& prefix) {
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      size_t diagonal = row[0];
      row[0] = i;
      for (size_t j = 1; j <= b.size(); ++j) {
        const size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
        diagonal = up;
      }
    }
    return row[b.size()];
  };
  std::string best;
  size_t best_distance = std::max<size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const size_t d = distance(word, c);
    if (d < best_distance) best = c, best_distance = d;
  }
  return best.empty() ? "" : " (did you mean " + prefix + best + "?)";
}

namespace {

// The description without a leading tag ("calibrate: ", "ceres: ", "Paper flow: ", ...).
std::string Untagged(const std::string& d) {
  const size_t colon = d.find(": ");
  if (colon == std::string::npos || colon > 12) return d;
  for (size_t k = 0; k < colon; ++k)
    if (!std::isalpha(static_cast<unsigned char>(d[k])) && d[k] != ' ') return d;
  std::string out = d.substr(colon + 2);
  if (!out.empty()) out[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(out[0])));
  return out;
}

// A default as it would be written: 0.1, not 0.10000000000000001.
std::string DefaultText(const gflags::CommandLineFlagInfo& info) {
  if (info.type == "string") return "\"" + info.default_value + "\"";
  if (info.type != "double") return info.default_value;
  const double v = std::strtod(info.default_value.c_str(), nullptr);
  char buf[64];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof(buf), "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string text = buf;  // 1e-07 -> 1e-7, as a person writes it
  for (const char* e : {"e-0", "e+0"}) {
    const size_t p = text.find(e);
    if (p != std::string::npos) text.erase(p + 2, 1);
  }
  return text;
}

void PrintWrapped(const std::string& d) {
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

const FlagUse* FindUse(const Command& command, const std::string& name) {
  for (const FlagUse& f : command.flags)
    if (name == f.name) return &f;
  return nullptr;
}

std::vector<std::string>& Positional() {
  static std::vector<std::string> args;
  return args;
}

std::vector<std::string>& GivenFlags() {
  static std::vector<std::string> given;
  return given;
}

}  // namespace

void PrintCommandHelp(const Command& command) {
  std::printf("eocal %s: %s\n\nUsage:\n%s\n\n", command.name, command.summary, command.usage);
  if (command.positional != nullptr) std::printf("Arguments:\n  %s\n\n", command.positional);
  std::printf("Flags:\n");
  for (const FlagUse& use : command.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(use.name, &info)) continue;
    std::printf("  --%s (%s, default %s)\n", info.name.c_str(), info.type.c_str(),
                DefaultText(info).c_str());
    std::string help = use.help != nullptr ? std::string(use.help) : Untagged(info.description);
    // Sentence case, whatever the flag's own description starts with.
    if (!help.empty() && help[0] >= 'a' && help[0] <= 'z') help[0] = help[0] - 'a' + 'A';
    PrintWrapped(help);
  }
}

// A decimal integer, or (with `fraction`) a decimal number with an optional exponent: no
// hexadecimal, no inf or nan.
static bool IsDecimalNumber(const std::string& s, bool fraction) {
  size_t i = 0, digits = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  for (; i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])); ++i) ++digits;
  if (fraction && i < s.size() && s[i] == '.')
    for (++i; i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])); ++i) ++digits;
  if (digits == 0) return false;
  if (fraction && i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    size_t exponent = 0;
    for (; i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])); ++i) ++exponent;
    if (exponent == 0) return false;
  }
  return i == s.size();
}

void ParseCommandFlags(const Command& command, int argc, char** argv, int first) {
  const std::string sub = command.name;
  const std::string hint = "see `eocal " + sub + " --help` for its flags";
  for (int i = first; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg.size() < 2 || arg[0] != '-') && command.positional != nullptr) {
      Positional().push_back(arg);
      continue;
    }
    if (arg.size() < 2 || arg[0] != '-')
      throw UsageError("unexpected argument '" + arg + "' for `eocal " + sub +
                           "`: flags are written --name=value",
                       hint);
    const std::string body = arg.substr(arg[1] == '-' ? 2 : 1);
    const size_t eq = body.find('=');
    std::string name = body.substr(0, eq);
    std::string value = eq == std::string::npos ? "" : body.substr(eq + 1);
    gflags::CommandLineFlagInfo info;
    bool known = gflags::GetCommandLineFlagInfo(name.c_str(), &info);
    if (!known && name.rfind("no", 0) == 0 && eq == std::string::npos &&
        gflags::GetCommandLineFlagInfo(name.substr(2).c_str(), &info) && info.type == "bool") {
      name = name.substr(2);
      value = "false";
      known = true;
    } else if (known && eq == std::string::npos) {
      if (info.type == "bool") {
        value = "true";
      } else if (i + 1 < argc) {
        value = argv[++i];
      } else {
        throw UsageError("--" + name + " needs a value (--" + name + "=VALUE)", hint);
      }
    }
    std::vector<std::string> flag_names;
    for (const FlagUse& use : command.flags) flag_names.push_back(use.name);
    if (!known)
      throw UsageError("unknown flag --" + name + " for `eocal " + sub + "`" +
                           DidYouMean(name, flag_names, "--"),
                       hint);
    if (FindUse(command, name) == nullptr && name != "v")
      throw UsageError("--" + name + " is not a flag of `eocal " + sub + "`" +
                           DidYouMean(name, flag_names, "--"),
                       hint);
    if (FlagGiven(name.c_str()))
      throw UsageError("--" + name + " is given twice", "give each flag once (the last would win)");
    // Numbers are decimal (gflags would also take 0x10 for 16, and inf or nan for a double).
    if ((info.type == "double" || info.type == "int32" || info.type == "int64" ||
         info.type == "uint64") &&
        !IsDecimalNumber(value, info.type == "double"))
      throw UsageError("invalid value '" + value + "' for --" + name + " (" + info.type +
                           "): not a decimal number",
                       "write e.g. --" + name + "=" + info.default_value);
    if (gflags::SetCommandLineOption(name.c_str(), value.c_str()).empty())
      throw UsageError("invalid value '" + value + "' for --" + name + " (" + info.type + ")",
                       hint);
    GivenFlags().push_back(name);
  }
}

const std::vector<std::string>& PositionalArgs() { return Positional(); }

bool FlagGiven(const char* name) {
  for (const std::string& g : GivenFlags())
    if (g == name) return true;
  return false;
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

void Progress::Update(double fraction, const std::string& detail) {
  if (!enabled_) return;
  using Clock = std::chrono::steady_clock;
  const double now = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  if (now - last_ < 0.2) return;
  last_ = now;
  shown_ = true;
  std::fprintf(stderr, "\r%s: %3.0f%% %s", label_.c_str(), 100.0 * fraction, detail.c_str());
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

namespace {
std::FILE* g_messages = stdout;
}  // namespace

std::FILE* Messages() { return g_messages; }

void KeepMessagesOffStandardOutput(const eocal::OutputFiles& outputs) {
  if (!outputs.WritesToStandardOutput()) return;
  std::fflush(stdout);
  g_messages = stderr;
}

int ReportError(const std::string& message) {
  std::fprintf(stderr, "eocal: error: %s\n", message.c_str());
  return 1;
}

}  // namespace eocal_cli
