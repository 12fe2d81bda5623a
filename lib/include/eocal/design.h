// Survey design: the Fisher information of a survey for the 7 parameters and the covariance it
// predicts (the Cramér-Rao bound), before any field work or to judge an estimator.
#ifndef EOCAL_DESIGN_H_
#define EOCAL_DESIGN_H_

#include <Eigen/Core>

#include "eocal/calibration.h"
#include "eocal/observations.h"
#include "eocal/refine.h"

namespace eocal {

// Fisher information of the 7 parameters (ParameterIndex order and units: deg, length, deg) for
// the refinement's measurement model (pointing_residual.h) with the a priori sigmas of `options`
// (sigma_arcsec, sigma_range, use_ranges), evaluated at `calibration` on the targets and readings
// of `set`: sum over observations of J^T J of the whitened residuals. Its inverse, when it
// exists, is the Cramér-Rao bound on the covariance of any unbiased estimator.
Eigen::Matrix<double, kNumParameters, kNumParameters> FisherInformation(
    const RefineOptions& options, const ObservationSet& set, const Calibration& calibration);

}  // namespace eocal

#endif  // EOCAL_DESIGN_H_
