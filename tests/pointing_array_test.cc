// The tests of lib/src/estimation/pointing_array.h (the solver's view of the observations).
#include "estimation/pointing_array.h"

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
#include "estimation/pointing_cost.h"
#include "estimation/problem_builder.h"
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "estimation_fixtures.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

namespace {

// A view gives what MakePointingObservation() gives, bit for bit, whether every observation has
// one weight (the scales stored once) or not (stored per observation), on one thread or two.
TEST(PointingArray, ViewEqualsMakePointingObservationWithUniformAndMixedWeights) {
  SimulationOptions sim;
  sim.num_targets = 25000;  // more than one chunk of 10,000 on two threads
  const SimulatedSurvey survey = Simulate(sim, TruthWithTerms());
  for (const bool mixed : {false, true}) {
    ObservationSet set = survey.observations;
    // Mixed: another weight and a masked observation in the second chunk only.
    if (mixed) {
      set.observations[17000].weight = 2.5;
      set.observations[24000].weight = 0.0;
    }
    for (const int threads : {1, 2}) {
      SCOPED_TRACE(std::string(mixed ? "mixed" : "uniform") + " weights, " +
                   std::to_string(threads) + " thread(s)");
      const std::unique_ptr<PointingArray> view =
          PointingArray::View(set.observations, set.reference_sigma, set.reference_sigma_vertical,
                              4e-5, 0.3, true, 1.25, threads);
      ASSERT_EQ(view->size(), set.observations.size());
      for (size_t i = 0; i < set.observations.size(); ++i) {
        const PointingObservation a = (*view)[i];
        const PointingObservation b =
            MakePointingObservation(set.observations[i], 4e-5, 0.3, true, 1.25);
        ASSERT_EQ(a.angle_scale, b.angle_scale) << i;
        ASSERT_EQ(a.range_scale, b.range_scale) << i;
        ASSERT_EQ(a.cos_az, b.cos_az) << i;
        ASSERT_EQ(a.sin_el, b.sin_el) << i;
        ASSERT_EQ(a.gimbal_range, b.gimbal_range) << i;
      }
      if (mixed) {
        EXPECT_EQ((*view)[24000].angle_scale, 0.0);
      }
    }
  }
}

}  // namespace
}  // namespace internal
}  // namespace eocal
