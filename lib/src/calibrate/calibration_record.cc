#include "eocal/calibration_record.h"

namespace eocal {

std::string PredictedPointingSourceText(const CalibrationRecord& record) {
  return record.predicted_pointing_source == "cross-validation"
             ? "cross-validated, a new reading's noise included"
             : "the calibration's own uncertainty, from its covariance at the survey's targets";
}

std::vector<TermEstimate> TermsOfCalibration(const Calibration& calibration) {
  std::vector<TermEstimate> terms;
  for (int k : TermIdsOf(calibration)) {
    TermEstimate t;
    t.term = k;
    t.value = calibration.TermValue(k);
    t.sigma.reason = "no covariance";
    terms.push_back(t);
  }
  return terms;
}

IdentifiabilityRecord RefinementRecord::identifiability() const {
  IdentifiabilityRecord id;
  id.determined = summary.IsFullyDetermined();
  id.rank = summary.rank;
  id.num_free_parameters = summary.num_free_parameters;
  id.undetermined = summary.undetermined;
  id.not_determined_in_practice = summary.weakly_determined;
  return id;
}

}  // namespace eocal
