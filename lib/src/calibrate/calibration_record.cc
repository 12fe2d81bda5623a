#include "eocal/calibration_record.h"

namespace eocal {

std::vector<TermEstimate> TermsOfCalibration(const Calibration& calibration) {
  std::vector<TermEstimate> terms;
  for (int k = 0; k < kNumTerms; ++k) {
    TermEstimate t;
    t.term = k;
    t.value = calibration.TermValue(k);
    t.sigma.reason = "no covariance";
    terms.push_back(t);
  }
  return terms;
}

}  // namespace eocal
