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
  // Which observations the paper_passes are of, shown with the plot (empty: all of them).
  std::string paper_flow_note;
  // A star run read in TPOINT's S=0 convention: its model as TPOINT names and signs it (IA IE
  // AN AW and the terms, arcsec, with TPOINT's sigmas; the term list `--tpoint_output` writes),
  // shown in place of the north_cw terms table, with `tpoint_note` saying which sigma it is.
  struct TpointTerm {
    std::string name;
    double value_arcsec = 0.0, sigma_arcsec = 0.0;
  };
  std::vector<TpointTerm> tpoint_terms;
  std::string tpoint_note;
};

// The paper's flow for the report's convergence plot: at most 300 passes of `options`, on every
// k-th observation of `set` when it has more than kReportFlowSample (the plot shows how the
// passes' RMS converges, which a sample shows as well, in a fraction of the time at 1e6).
// *diverged: the flow stopped because it diverged; *note: ReportOptions::paper_flow_note. Empty
// (no passes) when the flow cannot run on these data.
constexpr size_t kReportFlowSample = 20000;
std::vector<PaperFlowPass> PaperFlowForReport(const PaperFlowOptions& options,
                                              const ObservationSet& set, bool* diverged,
                                              std::string* note);

// `record` as written by Calibrate() (residuals recomputed when it has none); `paper_passes` the
// per-pass trace of the paper's flow on the same observations (may be empty); the refinement's
// iteration costs are taken from record.refinement when present.
std::string RenderHtmlReport(const CalibrationRecord& record, const ObservationSet& set,
                             const std::vector<PaperFlowPass>& paper_passes,
                             const ReportOptions& options);

}  // namespace eocal

#endif  // EOCAL_REPORT_H_
