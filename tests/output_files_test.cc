// The tests of eocal/output_files.h: outputs written together, never over an input or another
// output (through any link), keeping a replaced file's mode and group.
#include "eocal/output_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "eocal/error.h"
#include "test_support.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The message of Check() for outputs `a` and `b`, "" when it passes.
std::string CheckTwo(const std::string& a, const std::string& b) {
  OutputFiles out;
  out.AddOutput("--output", a);
  out.AddOutput("--report", b);
  try {
    out.Check();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(OutputFiles, ADanglingLinkToAnotherOutputIsThatOutput) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(::symlink("a.json", (dir + "/alink.json").c_str()), 0);  // a.json does not exist
  EXPECT_THAT(CheckTwo(dir + "/a.json", dir + "/alink.json"),
              HasSubstr("--report and --output name the same file"));
  // A chain of two links, the second dangling too.
  ASSERT_EQ(::symlink("alink.json", (dir + "/chain.json").c_str()), 0);
  EXPECT_THAT(CheckTwo(dir + "/a.json", dir + "/chain.json"), HasSubstr("name the same file"));
  // Through a link to the directory.
  ASSERT_EQ(::symlink(".", (dir + "/here").c_str()), 0);
  EXPECT_THAT(CheckTwo(dir + "/a.json", dir + "/here/alink.json"), HasSubstr("same file"));
  // Two different new files are fine.
  EXPECT_EQ(CheckTwo(dir + "/a.json", dir + "/b.json"), "");
}

TEST(OutputFiles, AReplacedFileKeepsItsModeAndGroup) {
  const std::string dir = eocal_test::TempDir();
  const std::string path = dir + "/cal.json";
  eocal_test::WriteText(path, "old\n");
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  // Another group the process may give (root: any; otherwise one of its own), when there is one.
  gid_t group = ::getegid();
  if (::geteuid() == 0) group = group == 1 ? 2 : 1;
  const bool other_group = ::chown(path.c_str(), static_cast<uid_t>(-1), group) == 0;
  WriteFileAtomically(path, "new\n");
  EXPECT_EQ(Slurp(path), "new\n");
  struct stat st;
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  if (other_group) {
    EXPECT_EQ(st.st_gid, group);
  }
  // A new file gets the umask's permissions, as any new file.
  const mode_t mask = ::umask(022);
  WriteFileAtomically(dir + "/new.json", "x\n");
  ::umask(mask);
  ASSERT_EQ(::stat((dir + "/new.json").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0644u);
}

}  // namespace
}  // namespace eocal
