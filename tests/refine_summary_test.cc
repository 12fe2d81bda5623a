// The tests of the refinement's summary reports (eocal/refine.h,
// lib/src/estimation/refine_summary.cc).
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
#include "estimation/robust_scale.h"
#include "estimation/solver_state.h"
#include "test_support.h"

namespace eocal {
namespace internal {

using ::testing::HasSubstr;

TEST(RefineSummary, ReportsTermsInTheirUnitsAndTheReasons) {
  RefineSummary summary;
  summary.converged = true;
  TermEstimate rc;
  rc.term = kTermRC;
  rc.value = 0.25;
  rc.sigma.value = 0.05;
  TermEstimate tf;
  tf.term = kTermTF;
  tf.value = 1.5;
  tf.sigma.reason = "held fixed";
  TermEstimate tx;  // tiny: significant digits, not four zero decimals
  tx.term = kTermTX;
  tx.value = -4.516e-7;
  tx.sigma.value = 3.696e-7;
  summary.terms = {rc, tf, tx};
  const std::string report = summary.FullReport();
  EXPECT_THAT(report, HasSubstr("RC = 0.2500 +- 0.0500 m (t = 5.0)"));
  EXPECT_THAT(report, HasSubstr("TF = 1.5000 arcsec (held fixed)"));
  EXPECT_THAT(report, HasSubstr("TX = -4.52e-07 +- 3.7e-07 arcsec (t = -1.2)"));
  EXPECT_THAT(summary.BriefReport(), HasSubstr("converged"));
}

}  // namespace internal
}  // namespace eocal
