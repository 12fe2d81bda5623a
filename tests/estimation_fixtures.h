// Fixtures shared by the tests of the refinement's phases (solver_state_test.cc,
// pointing_cost_test.cc, pointing_array_test.cc, initial_guess_test.cc, outlier_refit_test.cc).
#ifndef EOCAL_TESTS_ESTIMATION_FIXTURES_H_
#define EOCAL_TESTS_ESTIMATION_FIXTURES_H_

#include <Eigen/Dense>
#include <memory>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/simulate.h"
#include "estimation/pointing_array.h"

namespace eocal {
namespace internal {

// A calibration with every axis and range term.
inline Calibration TruthWithTerms() {
  Calibration c = Calibration::FromParameters({0.3, -0.2, 41.0}, Eigen::Vector3d(0.4, -0.1, 0.7),
                                              0.05, AzimuthConvention::kNorthClockwise);
  c.terms.arcsec = {12.0, -7.0, 3.0, 0.5};
  c.range_terms.constant_m = 0.25;
  c.range_terms.scale_ppm = 30.0;
  return c;
}

// The solver's view of every observation of `set` into *obs (5 arcsec, 0.3 m, ranges), and a
// block's indices of them all.
inline std::shared_ptr<std::vector<int>> ViewOfAll(const ObservationSet& set, PointingArray* obs) {
  const int n = set.size();
  for (int i = 0; i < n; ++i)
    obs->Emplace(i, MakePointingObservation(set.observations[i], 5.0 / kArcsecPerRad, 0.3, true));
  auto all = std::make_shared<std::vector<int>>(n);
  for (int i = 0; i < n; ++i) (*all)[i] = i;
  return all;
}


// (so that the gradient is not zero).
struct SolverFixture {
  SolverFixture(const Calibration& truth, const SimulationOptions& sim)
      : survey(Simulate(sim, truth)),
        obs(survey.observations.size()),
        all(ViewOfAll(survey.observations, &obs)),
        start(truth) {
    start.translation_in_gimbal.x() += 0.5;
  }
  const SimulatedSurvey survey;
  PointingArray obs;
  const std::shared_ptr<std::vector<int>> all;
  Calibration start;
};

// The simulation options of a survey of `num_targets` targets.
inline SimulationOptions Targets(int num_targets) {
  SimulationOptions sim;
  sim.num_targets = num_targets;
  return sim;
}

// The solver's view of every observation of `set` into *obs, with angle sigma `sigma_arcsec`.
inline void FillPointing(const ObservationSet& set, double sigma_arcsec, PointingArray* obs) {
  for (int i = 0; i < set.size(); ++i)
    obs->Emplace(
        i, MakePointingObservation(set.observations[i], sigma_arcsec / kArcsecPerRad, 0.3, true));
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_TESTS_ESTIMATION_FIXTURES_H_
