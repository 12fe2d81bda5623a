#include "eocal/calibration_record.h"

namespace eocal {

std::vector<TermEstimate> TermsOfCalibration(const Calibration& calibration) {
  std::vector<TermEstimate> terms;
  for (int k = 0; k < kNumTerms; ++k) {
    TermEstimate t;
    t.term = k;
    t.value = k < kNumAxisTerms ? calibration.terms.arcsec[k]
              : k == kTermRC    ? calibration.range_terms.constant_m
                                : calibration.range_terms.scale_ppm;
    t.sigma.reason = "no covariance";
    terms.push_back(t);
  }
  return terms;
}

}  // namespace eocal
