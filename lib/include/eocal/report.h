// A calibration report a person reads at a glance: one self-contained HTML file (inline SVG, no
// scripts, no network) with the parameters and their sigmas, the fit statistics, residual plots,
// a polar sky plot of the residual vectors with the outliers marked, and the convergence of the
// paper's flow beside the refinement's.
#ifndef EOCAL_REPORT_H_
#define EOCAL_REPORT_H_

#include <string>
#include <vector>

#include "eocal/calibration_record.h"
#include "eocal/observations.h"
#include "eocal/paper_flow.h"

namespace eocal {

struct ReportOptions {
  std::string title = "eocal calibration report";
  std::string observations_path;     // shown in the header
  std::string created;               // date/time text shown in the header (may be empty)
  bool paper_flow_diverged = false;  // the paper_passes stopped because the flow diverged
};

// `record` as written by Calibrate() (residuals recomputed when it has none); `paper_passes` the
// per-pass trace of the paper's flow on the same observations (may be empty); the refinement's
// iteration costs are taken from record.refinement when present.
std::string RenderHtmlReport(const CalibrationRecord& record, const ObservationSet& set,
                             const std::vector<PaperFlowPass>& paper_passes,
                             const ReportOptions& options);

}  // namespace eocal

#endif  // EOCAL_REPORT_H_
