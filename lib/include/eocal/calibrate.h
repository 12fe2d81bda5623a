// One call from observations to a complete calibration record, for any method: what
// `eocal calibrate` and `eocal compare` run, reusable by analysis tools.
#ifndef EOCAL_CALIBRATE_H_
#define EOCAL_CALIBRATE_H_

#include <string>

#include "eocal/calibrate_options.h"
#include "eocal/calibration_record.h"
#include "eocal/observations.h"
#include "eocal/paper_flow.h"
#include "eocal/refine.h"
#include "eocal/term_selection.h"
#include "eocal/types.h"

namespace eocal {

struct CalibrateSummary {
  double seconds = 0.0;  // wall time of the estimation
  std::string brief;     // one-line report of the estimator
  bool usable = true;    // false when the estimate should not be used as is
  std::string full;      // multi-line report (method ceres)
};

// Runs `options.method` on `set` and fills `record` (parameters, RMS, iterations, residuals).
// Throws eocal::Error for invalid options or data that do not determine a calibration.
void Calibrate(const CalibrateOptions& options, const ObservationSet& set,
               CalibrationRecord* record, CalibrateSummary* summary);

}  // namespace eocal

#endif  // EOCAL_CALIBRATE_H_
