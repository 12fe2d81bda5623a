// The tests of eocal/observations.h (the set of observations, its ids and its checks).
#include "eocal/observations.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace eocal {
namespace {

TEST(ObservationSet, AddKeepsTheIdsAlignedWithTheObservations) {
  ObservationSet set;
  set.Add(Observation());  // no ids yet: the list stays empty
  set.Add(Observation());
  EXPECT_TRUE(set.ids.empty());
  EXPECT_FALSE(set.HasIds());
  EXPECT_EQ(set.id(1), "");
  set.Add(Observation(), "third");
  set.Add(Observation());
  ASSERT_EQ(set.ids.size(), 4u);
  EXPECT_TRUE(set.HasIds());
  EXPECT_EQ(set.id(0), "");
  EXPECT_EQ(set.id(2), "third");
  EXPECT_EQ(set.id(3), "");
  EXPECT_EQ(set.id(7), "");  // beyond the list: no id
  EXPECT_EQ(DescribeObservation(set, 2), "observation 3 (id 'third')");
  EXPECT_EQ(DescribeObservation(set, 0), "observation 1");
}

TEST(ObservationSet, AllHaveGimbalRangeOnThreadsAgreesWithOneThread) {
  ObservationSet set;
  for (int threads : {1, 2, 4}) EXPECT_FALSE(set.AllHaveGimbalRange(threads));  // empty
  Observation o;
  o.gimbal_range = 100.0;
  for (int i = 0; i < 300000; ++i) set.Add(o);
  for (int threads : {1, 2, 4}) EXPECT_TRUE(set.AllHaveGimbalRange(threads)) << threads;
  for (size_t missing : {size_t{0}, size_t{150000}, set.observations.size() - 1}) {
    ObservationSet one = set;
    one.observations[missing].gimbal_range = std::nan("");
    for (int threads : {1, 2, 4})
      EXPECT_FALSE(one.AllHaveGimbalRange(threads)) << missing << " " << threads;
  }
}

}  // namespace
}  // namespace eocal
