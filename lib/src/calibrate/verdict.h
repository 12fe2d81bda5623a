// Internal: the verdict of a calibration (CalibrationRecord::usable and its reasons), one rule
// per method: the refinement's own (RefineSummary::UnusableReasons()), the paper's flow's
// convergence, and for the closed forms a residual check against blunders.
#ifndef EOCAL_SRC_CALIBRATE_VERDICT_H_
#define EOCAL_SRC_CALIBRATE_VERDICT_H_

#include <string>
#include <vector>

#include "eocal/calibration_record.h"
#include "eocal/observations.h"

namespace eocal {
namespace internal {

// A least-squares closed form is blunder-pulled when the RMS of its sky residuals exceeds this
// many times what the bulk of them give (sqrt(2) x 1.4826 x the median |component|): 1 for
// Gaussian residuals, whatever their sigma.
constexpr double kMaxRmsOverRobustScale = 3.0;

// Why `record` (filled by its method from `set`) is not a solution to use; empty when it is.
std::vector<std::string> UnusableReasons(const CalibrationRecord& record,
                                         const ObservationSet& set);

// CalibrationRecord::predicted_pointing_arcsec and its source, for `record` fitted to `set`.
void PredictPointingError(const ObservationSet& set, CalibrationRecord* record);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_CALIBRATE_VERDICT_H_
