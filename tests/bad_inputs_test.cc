// The reliability corpus: tests/data/bad/*.case, one hostile or edge case per file, each run
// through the eocal program and checked for its exit code and a fragment of its message.
//
// A case file:
//   args: calibrate --observations=@DIR@/in.csv     (@DIR@ is a fresh directory)
//   exit: 1
//   message: is not a number                         (a fragment of stdout + stderr)
//   unchanged: in.csv                                (optional: files that must not change)
//   absent: out.json                                 (optional: files that must not exist)
//   edit: cal.json: OLD => NEW                       (optional, before the files: OLD, which
//                                                     must occur once, replaced; \n, \xHH)
//   file: in.csv                                     (then the file's text, up to the next
//   ...                                               'file:' line or the end; \xHH escapes;
//   \repeat N TEXT                                    a line TEXT N times)
//   file: cal.json from calibration.json             (the text of tests/data/bad/include/...,
//                                                     then any lines that follow)
// Shared fixtures live in include/ and are varied by edit: lines, so that a case holds only what
// is particular to it.
#include <dirent.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "test_support.h"

namespace {

struct Case {
  std::string name, args, message;
  int exit_code = -1;
  std::vector<std::string> unchanged, absent;
  std::vector<std::pair<std::string, std::string>> files;
  struct Edit {
    std::string file, from, to;
  };
  std::vector<Edit> edits;
};

// \xHH escapes (and \n when `newlines`).
std::string Unescape(const std::string& s, bool newlines = false) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 3 < s.size() + 0 && s[i + 1] == 'x') {
      out += static_cast<char>(std::stoi(s.substr(i + 2, 2), nullptr, 16));
      i += 3;
    } else if (newlines && s[i] == '\\' && i + 1 < s.size() && s[i + 1] == 'n') {
      out += '\n';
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A content line "\repeat N TEXT": TEXT and a newline, N times.
bool AppendRepeat(const std::string& line, std::string* file) {
  if (line.rfind("\\repeat ", 0) != 0) return false;
  size_t end = 0;
  const int n = std::stoi(line.substr(8), &end);
  const size_t text_at = 8 + end + (8 + end < line.size() ? 1 : 0);
  const std::string text = Unescape(line.substr(std::min(text_at, line.size())));
  for (int k = 0; k < n; ++k) *file += text + "\n";
  return true;
}

// "cal.json: OLD => NEW"
Case::Edit ParseEdit(const std::string& value) {
  const size_t colon = value.find(": ");
  const size_t arrow = value.find(" =>", colon);
  EXPECT_TRUE(colon != std::string::npos && arrow != std::string::npos) << "bad edit: " << value;
  if (colon == std::string::npos || arrow == std::string::npos) return {};
  std::string to = value.substr(arrow + 3);
  if (!to.empty() && to.front() == ' ') to.erase(0, 1);
  return {value.substr(0, colon), Unescape(value.substr(colon + 2, arrow - colon - 2), true),
          Unescape(to, true)};
}

void ApplyEdits(Case* c) {
  for (const Case::Edit& e : c->edits) {
    auto file = std::find_if(c->files.begin(), c->files.end(),
                             [&](const auto& f) { return f.first == e.file; });
    ASSERT_NE(file, c->files.end()) << "edit of a file the case has not: " << e.file;
    const size_t at = file->second.find(e.from);
    ASSERT_NE(at, std::string::npos) << e.file << " has no '" << e.from << "'";
    ASSERT_EQ(file->second.find(e.from, at + 1), std::string::npos)
        << e.file << " has '" << e.from << "' more than once";
    file->second.replace(at, e.from.size(), e.to);
  }
}

Case ReadCase(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  Case c;
  c.name = name;
  std::string line;
  std::string* file = nullptr;
  while (std::getline(in, line)) {
    if (file != nullptr && line.rfind("file: ", 0) != 0) {
      if (!AppendRepeat(line, file)) *file += Unescape(line) + "\n";
      continue;
    }
    auto value = [&](const char* key) { return line.substr(std::string(key).size()); };
    if (line.rfind("args: ", 0) == 0) c.args = value("args: ");
    if (line.rfind("exit: ", 0) == 0) c.exit_code = std::stoi(value("exit: "));
    if (line.rfind("message: ", 0) == 0) c.message = value("message: ");
    if (line.rfind("unchanged: ", 0) == 0) c.unchanged.push_back(value("unchanged: "));
    if (line.rfind("absent: ", 0) == 0) c.absent.push_back(value("absent: "));
    if (line.rfind("edit: ", 0) == 0) c.edits.push_back(ParseEdit(value("edit: ")));
    if (line.rfind("file: ", 0) == 0) {
      std::string file_name = value("file: "), text;
      const size_t from = file_name.find(" from ");
      if (from != std::string::npos) {
        text = Slurp(eocal_test::DataPath("bad/include/" + file_name.substr(from + 6)));
        file_name.erase(from);
      }
      c.files.emplace_back(file_name, text);
      file = &c.files.back().second;
    }
  }
  ApplyEdits(&c);
  return c;
}

std::vector<std::string> CaseNames() {
  std::vector<std::string> names;
  const std::string dir = eocal_test::DataPath("bad");
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.substr(n.size() - 5) == ".case")
        names.push_back(n.substr(0, n.size() - 5));
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

class BadInput : public ::testing::TestWithParam<std::string> {};

TEST_P(BadInput, GivesItsExitCodeAndMessage) {
  const Case c = ReadCase(eocal_test::DataPath("bad/" + GetParam() + ".case"), GetParam());
  ASSERT_FALSE(c.args.empty()) << "no args: line";
  ASSERT_GE(c.exit_code, 0) << "no exit: line";
  const std::string dir = eocal_test::TempDir();
  for (const auto& [name, text] : c.files) eocal_test::WriteText(dir + "/" + name, text);
  std::vector<std::string> before;
  for (const std::string& f : c.unchanged) before.push_back(Slurp(dir + "/" + f));
  std::string args = c.args;
  for (size_t p; (p = args.find("@DIR@")) != std::string::npos;) args.replace(p, 5, dir);
  const auto r = eocal_test::RunEocal(args);
  EXPECT_EQ(r.exit_code, c.exit_code) << r.output;
  EXPECT_NE(r.output.find(c.message), std::string::npos)
      << "expected the message to contain '" << c.message << "'; got:\n"
      << r.output;
  EXPECT_EQ(r.output.find("json.exception"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("basic_string"), std::string::npos) << r.output;
  for (size_t k = 0; k < c.unchanged.size(); ++k)
    EXPECT_EQ(Slurp(dir + "/" + c.unchanged[k]), before[k]) << c.unchanged[k] << " changed";
  for (const std::string& f : c.absent)
    EXPECT_FALSE(eocal_test::FileExists(dir + "/" + f)) << f << " exists";
  // No temporary file is left behind.
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d))
      EXPECT_EQ(std::string(e->d_name).find(".tmp."), std::string::npos) << e->d_name;
    closedir(d);
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(CaseNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

}  // namespace

// Fault injection: a full filesystem and a signal during the write lose nothing and leave no
// temporary file.
namespace {

std::string Simulated(const std::string& dir, int targets) {
  const std::string path = dir + "/s.csv";
  EXPECT_EQ(eocal_test::RunEocal("simulate --num_targets=" + std::to_string(targets) +
                                 " --output=" + path)
                .exit_code,
            0);
  return path;
}

bool HasTemporary(const std::string& dir) {
  bool found = false;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d))
      found = found || std::string(e->d_name).find(".tmp.") != std::string::npos;
    closedir(d);
  }
  return found;
}

TEST(FaultInjection, AFullFilesystemKeepsTheOldFilesAndLeavesNoTemporary) {
  const std::string dir = eocal_test::TempDir();
  const std::string fs = dir + "/small";
  ASSERT_EQ(system(("mkdir -p " + fs).c_str()), 0);
  if (system(("mount -t tmpfs -o size=64k tmpfs " + fs + " 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root): the full-disk case is not run";
  const std::string survey = Simulated(dir, 600);  // its JSON is well over 64 KiB
  eocal_test::WriteText(fs + "/cal.json", "old calibration\n");
  eocal_test::WriteText(dir + "/out.json", "old output\n");
  const auto full =
      eocal_test::RunEocal("calibrate --observations=" + survey + " --output=" + fs + "/cal.json");
  const auto together =
      eocal_test::RunEocal("calibrate --observations=" + survey + " --output=" + dir +
                           "/out.json --report=" + fs + "/r.html");
  const std::string cal = Slurp(fs + "/cal.json");
  const bool tmp_left = HasTemporary(fs);
  EXPECT_EQ(system(("umount " + fs).c_str()), 0);
  EXPECT_EQ(full.exit_code, 1) << full.output;
  EXPECT_NE(full.output.find("No space left on device"), std::string::npos) << full.output;
  EXPECT_EQ(cal, "old calibration\n");
  EXPECT_FALSE(tmp_left);
  // The outputs are atomic together: the report did not fit, so out.json was not replaced.
  EXPECT_EQ(together.exit_code, 1) << together.output;
  EXPECT_EQ(Slurp(dir + "/out.json"), "old output\n");
  EXPECT_FALSE(HasTemporary(dir));
}

TEST(FaultInjection, SigtermDuringTheWriteRemovesTheTemporary) {
  const std::string dir = eocal_test::TempDir();
  const std::string survey = Simulated(dir, 200);
  for (const char* sig : {"15", "2"}) {  // SIGTERM, SIGINT
    eocal_test::WriteText(dir + "/cal.json", "old calibration\n");
    const auto r = eocal_test::RunEocal("calibrate --observations=" + survey + " --output=" + dir +
                                            "/cal.json --report=" + dir + "/r.html",
                                        std::string("EOCAL_TEST_SIGNAL_AFTER_STAGE=") + sig);
    // Ended by the signal (the shell reports 128 + N).
    EXPECT_TRUE(r.exit_code == -1 || r.exit_code == 128 + std::atoi(sig))
        << r.exit_code << r.output;
    EXPECT_EQ(Slurp(dir + "/cal.json"), "old calibration\n");
    EXPECT_FALSE(eocal_test::FileExists(dir + "/r.html"));
    EXPECT_FALSE(HasTemporary(dir)) << "signal " << sig;
  }
}

TEST(FaultInjection, AFailedWriteToStandardOutputIsAnError) {
  const std::string dir = eocal_test::TempDir();
  const std::string survey = Simulated(dir, 50);
  const auto r = eocal_test::RunEocal("calibrate --observations=" + survey + " > /dev/full");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot write to standard output"), std::string::npos) << r.output;
  // A character device is written directly, never replaced.
  const auto null =
      eocal_test::RunEocal("calibrate --observations=" + survey + " --output=/dev/null");
  EXPECT_EQ(null.exit_code, 0) << null.output;
  struct stat st;
  ASSERT_EQ(stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

}  // namespace
