#include "eocal/id_list.h"

#include <gtest/gtest.h>

#include <string>

#include "eocal/observations.h"

namespace eocal {
namespace {

TEST(IdList, KeepsEachIdInOrderInOneBuffer) {
  IdList ids;
  EXPECT_TRUE(ids.empty());
  EXPECT_TRUE(ids.AllEmpty());
  ids.push_back("A1");
  ids.push_back("");
  ids.push_back("with,comma \"quoted\"");
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_EQ(ids[0], "A1");
  EXPECT_EQ(ids[1], "");
  EXPECT_EQ(ids[2], "with,comma \"quoted\"");
  EXPECT_FALSE(ids.AllEmpty());
}

TEST(IdList, AppendShiftsTheOtherListsIds) {
  IdList a, b;
  a.push_back("x");
  a.push_back("yy");
  b.push_back("");
  b.push_back("zzz");
  a.Append(b);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a[1], "yy");
  EXPECT_EQ(a[2], "");
  EXPECT_EQ(a[3], "zzz");
}

TEST(IdList, ResizeTruncatesOrPadsWithEmptyIds) {
  IdList ids;
  ids.push_back("one");
  ids.push_back("two");
  ids.push_back("three");
  ids.Resize(2);
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(ids[1], "two");
  ids.Resize(4);
  ASSERT_EQ(ids.size(), 4u);
  EXPECT_EQ(ids[1], "two");
  EXPECT_EQ(ids[2], "");
  EXPECT_EQ(ids[3], "");
  ids.push_back("five");
  EXPECT_EQ(ids[4], "five");
}

TEST(IdList, SetReplacesOneIdAndKeepsTheOthers) {
  IdList ids;
  for (const char* s : {"a", "bb", "ccc", "dddd"}) ids.push_back(s);
  ids.Set(1, "a longer id");
  ids.Set(3, "");
  ids.Set(0, "");
  const IdList copy = ids;
  EXPECT_EQ(copy, ids);
  EXPECT_EQ(ids[0], "");
  EXPECT_EQ(ids[1], "a longer id");
  EXPECT_EQ(ids[2], "ccc");
  EXPECT_EQ(ids[3], "");
  ids.Set(2, "c");
  EXPECT_NE(copy, ids);
  EXPECT_EQ(ids[2], "c");
  EXPECT_EQ(ids[1], "a longer id");
}

}  // namespace
}  // namespace eocal
