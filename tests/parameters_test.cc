// The tests of eocal/parameters.h (the one vocabulary of parameters and terms).
#include "eocal/parameters.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "eocal/simulate.h"
#include "eocal/types.h"
#include "estimation/covariance.h"
#include "estimation/identifiability.h"
#include "estimation/initial_guess.h"
#include "estimation/outlier_refit.h"
#include "estimation/pointing_array.h"
#include "estimation/pointing_cost.h"
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

TEST(Parameters, OneVocabularyForNamesUnitsAndLists) {
  EXPECT_STREQ(ParameterName(kPitchOffset), "pitch_offset");
  EXPECT_STREQ(InfoOfParameter(kRoll).json_key, "roll_deg");
  EXPECT_STREQ(InfoOfTerm(kTermRC).unit, "length");  // shown in the survey's length unit
  EXPECT_EQ(UnitText(InfoOfTerm(kTermRC), "ft"), "ft");
  EXPECT_EQ(UnitText(InfoOfParameter(kTx), "m"), "m");
  EXPECT_EQ(UnitText(InfoOfTerm(kTermCA), "ft"), "arcsec");
  EXPECT_STREQ(InfoOfTerm(kTermRS).unit, "ppm");
  EXPECT_STREQ(InfoOfTerm(kTermNPAE).unit, "arcsec");
  for (int k = 0; k < kNumAxisTerms; ++k) EXPECT_STREQ(TermName(k), AxisTermName(k));
  EXPECT_EQ(FindTerm("npae"), kTermNPAE);
  EXPECT_EQ(FindTerm("IA"), -1);
  TermSet terms;
  std::string error;
  ASSERT_TRUE(ParseTermList(" ca ,RC", &terms, &error)) << error;
  EXPECT_TRUE(terms[kTermCA] && terms[kTermRC] && !terms[kTermRS]);
  EXPECT_FALSE(ParseTermList("CA,XY", &terms, &error));
  EXPECT_THAT(error, HasSubstr("CA, NPAE, TF, TX, RC, RS"));
  FixedParameters fixed;
  ASSERT_TRUE(fixed.Parse("Rotation, ty, ca, rs", &error)) << error;
  EXPECT_TRUE(fixed.rotation && fixed.translation[1] && !fixed.translation[0]);
  EXPECT_TRUE(fixed.terms[kTermCA] && fixed.terms[kTermRS] && !fixed.terms[kTermRC]);
  EXPECT_TRUE(fixed.IsFixed(kYaw) && fixed.IsFixed(kTy) && !fixed.IsFixed(kPitchOffset));
  EXPECT_FALSE(fixed.Parse("yaw", &error));
  EXPECT_THAT(error, HasSubstr(FixableNamesText()));
  // TPOINT's =IE: the pitch offset held at 0; IA, AN, AW are parts of the rotation.
  FixedParameters ie;
  ASSERT_TRUE(ie.Parse("IE", &error)) << error;
  EXPECT_TRUE(ie.pitch_offset && ie.pitch_offset_at_zero);
  EXPECT_FALSE(fixed.Parse("AN", &error));
  EXPECT_THAT(error, HasSubstr("already one of the 7 parameters"));
}

}  // namespace internal
}  // namespace eocal
