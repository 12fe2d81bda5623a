// Survey design: the Fisher information of a survey for the 7 parameters and the covariance it
// predicts (the Cramér-Rao bound), before any field work or to judge an estimator.
#ifndef EOCAL_DESIGN_H_
#define EOCAL_DESIGN_H_

#include <Eigen/Core>

#include "eocal/calibration.h"
#include "eocal/observations.h"

namespace eocal {

// The a priori measurement sigmas of a survey (the refinement's weighting, refine.h).
struct MeasurementSigmas {
  double angle_arcsec = 5.0;  // one gimbal angle reading, arcsec
  double range = 0.5;         // one laser range, the survey's length unit
  bool use_ranges = true;     // false: angles only
};

// Fisher information of the 7 parameters (ParameterIndex order and units: deg, length, deg) for
// the refinement's measurement model (the axis and range terms of `calibration` included, held at
// their values) with `sigmas`, evaluated at `calibration` on the targets and readings of `set`:
// sum over observations of J^T J of the whitened residuals. Its inverse, when it exists, is the
// Cramér-Rao bound on the covariance of any unbiased estimator.
Eigen::Matrix<double, kNumParameters, kNumParameters> FisherInformation(
    const MeasurementSigmas& sigmas, const ObservationSet& set, const Calibration& calibration);

}  // namespace eocal

#endif  // EOCAL_DESIGN_H_
