// The paper's calibration flow (sec. 5, steps 1-9): closed form, then an iteration on the pitch
// offset in which R and T are fitted again on every pass.
//
//   d = d0
//   repeat:
//     3-5. p_i = rho_i u(a_i, e_i + d); fit R, T by the closed form (eqs. 2-5)
//     6.   B_i = R (p_i + T), converted back to angles
//     7.   d_i = mean_T = mean_i (reference elevation - elevation of B_i)
//     8.   d += d_i (added to the gimbal elevation readings)
//     9.   stop when the azimuth RMS and the elevation RMS between B and A are both below the
//          tolerance
//
// As in the paper, the result is R, T of the last pass and d = the sum of all d_i (including the
// last pass's, which is below the tolerance's order when the flow has converged).
#ifndef EOCAL_PAPER_FLOW_H_
#define EOCAL_PAPER_FLOW_H_

#include <functional>
#include <string>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/closed_form.h"
#include "eocal/observations.h"

namespace eocal {

struct PaperFlowOptions {
  // Step 9's stopping rule: both RMS values below this, in degrees (the paper's 1e-7).
  double tolerance_deg = 1e-7;
  // Iteration cap. The flow converges slowly: the SVD refit absorbs most of each correction.
  int max_iterations = 10000;
  // The offset before the first pass, degrees.
  double initial_pitch_offset_deg = 0.0;
  // Divergence: stop when the RMS (hypot of the azimuth and elevation RMS) has grown for this many
  // consecutive passes, or the offset leaves [-90, 90] deg, or a value is not finite.
  int divergence_passes = 20;
  // Called after each pass with its number (1-based), e.g. for a progress indication.
  std::function<void(int pass)> progress;
  ClosedFormOptions closed_form;

  bool IsValid(std::string* error) const;
};

// One pass of the flow.
struct PaperFlowPass {
  double rms_az_deg = 0.0;           // RMSe1 of this pass's fit
  double rms_el_deg = 0.0;           // RMSe2
  double mean_pitch_diff_deg = 0.0;  // mean_T (step 7): the increment d_i this pass found
  double offset_deg = 0.0;           // the sum of the d_i through this pass
};

struct PaperFlowSummary {
  std::vector<PaperFlowPass> passes;
  // True when step 9's rule was met; false when the iteration cap or divergence stopped the flow.
  bool converged = false;
  // True when the flow was stopped because it diverged (PaperFlowOptions::divergence_passes).
  bool diverged = false;
  ClosedFormSummary last_closed_form;
  std::string message;

  int num_passes() const { return static_cast<int>(passes.size()); }
  std::string BriefReport() const;
};

// Runs the flow on `set`. Throws eocal::Error when the closed form cannot be computed.
void EstimatePaperFlow(const PaperFlowOptions& options, const ObservationSet& set,
                       Calibration* calibration, PaperFlowSummary* summary);

}  // namespace eocal

#endif  // EOCAL_PAPER_FLOW_H_
