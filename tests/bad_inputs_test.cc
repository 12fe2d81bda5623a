// The reliability corpus: tests/data/bad/*.case, one hostile or edge case per file, each run
// through the eocal program and checked for its exit code and a fragment of its message.
//
// A case file:
//   args: calibrate --observations=@DIR@/in.csv     (@DIR@ is a fresh directory)
//   exit: 1
//   message: is not a number                         (a fragment of stdout + stderr)
//   unchanged: in.csv                                (optional: files that must not change)
//   absent: out.json                                 (optional: files that must not exist)
//   file: in.csv                                     (then the file's text, up to the next
//   ...                                               'file:' line or the end; \xHH escapes)
#include <gtest/gtest.h>

#include <dirent.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "test_support.h"

namespace {

struct Case {
  std::string name, args, message;
  int exit_code = -1;
  std::vector<std::string> unchanged, absent;
  std::vector<std::pair<std::string, std::string>> files;
};

std::string Unescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 3 < s.size() + 0 && s[i + 1] == 'x') {
      out += static_cast<char>(std::stoi(s.substr(i + 2, 2), nullptr, 16));
      i += 3;
    } else {
      out += s[i];
    }
  }
  return out;
}

Case ReadCase(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  Case c;
  c.name = name;
  std::string line;
  std::string* file = nullptr;
  while (std::getline(in, line)) {
    if (file != nullptr && line.rfind("file: ", 0) != 0) {
      *file += Unescape(line) + "\n";
      continue;
    }
    auto value = [&](const char* key) { return line.substr(std::string(key).size()); };
    if (line.rfind("args: ", 0) == 0) c.args = value("args: ");
    if (line.rfind("exit: ", 0) == 0) c.exit_code = std::stoi(value("exit: "));
    if (line.rfind("message: ", 0) == 0) c.message = value("message: ");
    if (line.rfind("unchanged: ", 0) == 0) c.unchanged.push_back(value("unchanged: "));
    if (line.rfind("absent: ", 0) == 0) c.absent.push_back(value("absent: "));
    if (line.rfind("file: ", 0) == 0) {
      c.files.emplace_back(value("file: "), "");
      file = &c.files.back().second;
    }
  }
  return c;
}

std::vector<std::string> CaseNames() {
  std::vector<std::string> names;
  const std::string dir = eocal_test::DataPath("bad");
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.substr(n.size() - 5) == ".case") names.push_back(n.substr(0, n.size() - 5));
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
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
      << "expected the message to contain '" << c.message << "'; got:\n" << r.output;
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
