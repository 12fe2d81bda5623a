#include "eocal/paper_flow.h"

#include <cmath>
#include <cstdio>

#include "eocal/residuals.h"

namespace eocal {

bool PaperFlowOptions::IsValid(std::string* error) const {
  if (!(tolerance_deg > 0.0)) {
    *error = "tolerance_deg (--paper_tolerance_deg) must be > 0";
    return false;
  }
  if (max_iterations < 1) {
    *error = "max_iterations (--paper_max_iterations) must be >= 1";
    return false;
  }
  if (divergence_passes < 1) {
    *error = "divergence_passes must be >= 1";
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
                converged  ? "converged"
                : diverged ? "diverged (stopped)"
                           : "NOT converged (iteration cap reached)",
                num_passes(), last.offset_deg, last.rms_az_deg, last.rms_el_deg);
  return buf;
}

namespace {

// Why the flow has diverged after its last pass, or "": the offset left [-90, 90] deg, a value is
// not finite, or the RMS grew for `limit` consecutive passes (*growing counts them).
std::string Divergence(const std::vector<PaperFlowPass>& passes, int limit, int* growing) {
  const PaperFlowPass& p = passes.back();
  if (!std::isfinite(p.offset_deg) || !std::isfinite(p.rms_az_deg) || !std::isfinite(p.rms_el_deg))
    return "a value is not finite";
  if (std::abs(p.offset_deg) > 90.0) return "the pitch offset left [-90, 90] deg";
  if (passes.size() >= 2) {
    const PaperFlowPass& q = passes[passes.size() - 2];
    *growing = std::hypot(p.rms_az_deg, p.rms_el_deg) > std::hypot(q.rms_az_deg, q.rms_el_deg)
                   ? *growing + 1
                   : 0;
  }
  if (*growing >= limit) return "the RMS grew for " + std::to_string(limit) + " consecutive passes";
  return "";
}

}  // namespace

void EstimatePaperFlow(const PaperFlowOptions& options, const ObservationSet& set,
                       Calibration* calibration, PaperFlowSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid paper-flow options: " + error);
  ValidateObservationsOnce(set);
  PaperFlowSummary local;
  PaperFlowSummary* s = summary ? summary : &local;
  *s = PaperFlowSummary();

  double offset = options.initial_pitch_offset_deg;
  int growing = 0;
  std::string divergence;
  for (int pass = 0; pass < options.max_iterations; ++pass) {
    // Steps 3-5.
    EstimateClosedForm(options.closed_form, set, offset, calibration, &s->last_closed_form);
    // Steps 6-7.
    const ResidualStatistics stats = ComputeResidualStatistics(*calibration, set);
    PaperFlowPass record;
    record.rms_az_deg = stats.rms_az_deg;
    record.rms_el_deg = stats.rms_el_deg;
    record.mean_pitch_diff_deg = stats.mean_el_deg;
    // Step 8: add d_i to the elevation readings (the offset is the running sum of the d_i).
    offset += stats.mean_el_deg;
    record.offset_deg = offset;
    s->passes.push_back(record);
    if (options.progress) options.progress(pass + 1);
    // Step 9: the 7 parameters are R, T of this pass and the sum of the d_i.
    if (stats.rms_az_deg < options.tolerance_deg && stats.rms_el_deg < options.tolerance_deg) {
      s->converged = true;
      break;
    }
    divergence = Divergence(s->passes, options.divergence_passes, &growing);
    if (!divergence.empty()) {
      s->diverged = true;
      break;
    }
  }
  calibration->pitch_offset_deg = offset;
  if (s->diverged) {
    s->message = "diverged after " + std::to_string(s->num_passes()) + " pass(es): " + divergence +
                 "; the result is the last pass, not a solution (the flow diverges when the ranges "
                 "vary widely: docs/refinement.md)";
  } else if (s->converged) {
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
