#include "eocal/paper_flow.h"

#include <cmath>
#include <cstdio>

#include "eocal/residuals.h"

namespace eocal {

bool PaperFlowOptions::IsValid(std::string* error) const {
  if (!(tolerance_deg > 0.0)) {
    *error = "tolerance_deg must be > 0";
    return false;
  }
  if (max_iterations < 1) {
    *error = "max_iterations must be >= 1";
    return false;
  }
  if (!std::isfinite(initial_pitch_offset_deg)) {
    *error = "initial_pitch_offset_deg must be finite";
    return false;
  }
  return closed_form.IsValid(error);
}

std::string PaperFlowSummary::BriefReport() const {
  char buf[256];
  const PaperFlowPass last = passes.empty() ? PaperFlowPass() : passes.back();
  std::snprintf(buf, sizeof(buf),
                "paper flow: %s after %d pass(es), offset %.9f deg, RMS az %.3e deg, el %.3e deg",
                converged ? "converged" : "NOT converged (iteration cap reached)", num_passes(),
                last.offset_deg, last.rms_az_deg, last.rms_el_deg);
  return buf;
}

void EstimatePaperFlow(const PaperFlowOptions& options, const ObservationSet& set,
                       Calibration* calibration, PaperFlowSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid paper-flow options: " + error);
  ValidateObservationsOnce(set);
  PaperFlowSummary local;
  PaperFlowSummary* s = summary ? summary : &local;
  *s = PaperFlowSummary();

  double offset = options.initial_pitch_offset_deg;
  for (int pass = 0; pass < options.max_iterations; ++pass) {
    // Steps 3-5.
    EstimateClosedForm(options.closed_form, set, offset, calibration, &s->last_closed_form);
    // Steps 6-7.
    ResidualStatistics stats;
    ComputeResiduals(*calibration, set, &stats);
    PaperFlowPass record;
    record.rms_az_deg = stats.rms_az_deg;
    record.rms_el_deg = stats.rms_el_deg;
    record.mean_pitch_diff_deg = stats.mean_el_deg;
    // Step 8: add d_i to the elevation readings (the offset is the running sum of the d_i).
    offset += stats.mean_el_deg;
    record.offset_deg = offset;
    s->passes.push_back(record);
    // Step 9: the 7 parameters are R, T of this pass and the sum of the d_i.
    if (stats.rms_az_deg < options.tolerance_deg && stats.rms_el_deg < options.tolerance_deg) {
      s->converged = true;
      break;
    }
  }
  calibration->pitch_offset_deg = offset;
  if (s->converged) {
    s->message = "converged: azimuth and elevation RMS below " +
                 std::to_string(options.tolerance_deg) + " deg after " +
                 std::to_string(s->num_passes()) + " pass(es)";
  } else {
    s->message = "NOT converged: the iteration cap of " + std::to_string(options.max_iterations) +
                 " pass(es) was reached before both RMS values fell below " +
                 std::to_string(options.tolerance_deg) +
                 " deg; the result is the last pass, not a converged solution";
  }
}

}  // namespace eocal
