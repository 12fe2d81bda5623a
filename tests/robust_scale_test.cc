// The tests of lib/src/estimation/robust_scale.h (the robust scale's median).
#include "estimation/robust_scale.h"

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
#include "estimation/problem_builder.h"
#include "estimation/solver_state.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

TEST(MedianOfNonNegative, EqualsNthElementOnTiesZerosAndWideRanges) {
  std::mt19937 rng(7);
  std::exponential_distribution<float> spread(1.0f);
  for (int size : {0, 1, 2, 3, 10, 1001, 32767, 32768, 60000}) {
    for (int kind = 0; kind < 4; ++kind) {
      std::vector<float> v(size);
      for (float& x : v) {
        x = kind == 0   ? spread(rng)                                    // continuous
            : kind == 1 ? static_cast<float>(rng() % 5)                  // ties, zeros
            : kind == 2 ? std::ldexp(spread(rng), rng() % 60 - 30)       // many decades
                        : 1.0f + static_cast<float>(rng() % 3) * 1e-7f;  // one bin
      }
      std::vector<float> sorted = v;
      const float expected =
          size == 0 ? 0.0f
                    : (std::nth_element(sorted.begin(), sorted.begin() + size / 2, sorted.end()),
                       sorted[size / 2]);
      EXPECT_EQ(MedianOfNonNegative(v), expected) << "size " << size << " kind " << kind;
    }
  }
  EXPECT_EQ(MedianOfNonNegative({std::numeric_limits<float>::infinity(), 1.0f, 2.0f}), 2.0f);
  EXPECT_EQ(MedianOfNonNegative({-0.0f, 1.0f, 0.0f, -0.0f, 3.0f}), 0.0f);  // -0 is 0
}

}  // namespace internal
}  // namespace eocal
