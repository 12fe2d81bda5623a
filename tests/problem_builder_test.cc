// The tests of lib/src/estimation/problem_builder.h (which parameters the problem frees).
#include "estimation/problem_builder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "eocal/parameters.h"
#include "eocal/simulate.h"
#include "eocal/types.h"
#include "estimation/covariance.h"
#include "estimation/identifiability.h"
#include "estimation/initial_guess.h"
#include "estimation/outlier_refit.h"
#include "estimation/pointing_array.h"
#include "estimation/pointing_cost.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

TEST(ProblemBuilder, FreesExactlyWhatIsNotHeld) {
  RefineOptions options;
  options.fixed.translation[1] = true;
  options.terms[kTermCA] = options.terms[kTermRS] = options.terms[kTermTF] = true;
  options.fixed.terms[kTermTF] = true;
  PointingArray obs(0);
  SolverState state;
  state.with_terms = true;
  const ProblemBuilder builder(options, obs, AzimuthConvention::kNorthClockwise, false);
  const Tangent t = builder.FreeTangent(&state);
  EXPECT_THAT(t.names, ::testing::ElementsAre(
                           "rotation about local x (East)", "rotation about local y (North)",
                           "rotation about local z (Up)", "tx", "tz", "pitch_offset", "RS", "CA"));
  // Directions only: no translation at all.
  const ProblemBuilder directions(options, obs, AzimuthConvention::kNorthClockwise, true);
  EXPECT_EQ(directions.FreeTangent(&state).size(), 6);
}

}  // namespace internal
}  // namespace eocal
