#include "eocal/calibrate.h"

#include <chrono>

namespace eocal {

const char* MethodName(Method method) {
  switch (method) {
    case Method::kSvd:
      return "svd";
    case Method::kPaper:
      return "paper";
  }
  return "?";
}

bool ParseMethod(const std::string& name, Method* method) {
  for (Method m : {Method::kSvd, Method::kPaper}) {
    if (name == MethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

void Calibrate(const CalibrateOptions& options, const ObservationSet& set,
               CalibrationRecord* record, CalibrateSummary* summary) {
  ValidateObservations(set);
  CalibrateSummary local;
  CalibrateSummary* s = summary ? summary : &local;
  *s = CalibrateSummary();
  *record = CalibrationRecord();
  record->method = MethodName(options.method);
  record->num_observations = set.size();
  const auto start = std::chrono::steady_clock::now();
  switch (options.method) {
    case Method::kSvd: {
      ClosedFormSummary cf;
      EstimateClosedForm(options.closed_form, set, 0.0, &record->calibration, &cf);
      s->brief = "svd closed form (eqs. 2-5) on " + std::to_string(set.size()) +
                 " observations, pitch offset not estimated (d = 0)";
      if (!cf.message.empty()) s->brief += "; " + cf.message;
      break;
    }
    case Method::kPaper: {
      PaperFlowOptions po = options.paper_flow;
      po.closed_form = options.closed_form;
      PaperFlowSummary ps;
      EstimatePaperFlow(po, set, &record->calibration, &ps);
      record->iterations = ps.passes;
      record->extra["converged"] = ps.converged;
      record->extra["message"] = ps.message;
      s->brief = ps.BriefReport();
      s->usable = ps.converged;
      break;
    }
  }
  s->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ResidualStatistics stats;
  std::vector<ObservationResidual> residuals = ComputeResiduals(record->calibration, set, &stats);
  record->rms_az_deg = stats.rms_az_deg;
  record->rms_el_deg = stats.rms_el_deg;
  record->sky_rms_arcsec = stats.sky_rms_arcsec;
  if (options.include_residuals) record->residuals = std::move(residuals);
}

}  // namespace eocal
