#include "eocal/calibrate.h"

#include <chrono>
#include <cmath>

#include "calibrate/verdict.h"
#include "eocal/closed_form.h"
#include "estimation/initial_guess.h"

namespace eocal {
namespace {

void CalibrateSvd(const CalibrateOptions& options, const ObservationSet& set,
                  CalibrationRecord* record, CalibrateSummary* s) {
  ValidateObservationsOnce(set);  // the closed form does not validate by itself
  ClosedFormSummary cf;
  EstimateClosedForm(internal::PaperFlowOnThreads(options.refine).closed_form, set, 0.0,
                     &record->calibration, &cf);
  s->brief = "svd closed form (eqs. 2-5) on " + std::to_string(set.size()) +
             " observations, pitch offset not estimated (d = 0)";
  if (!cf.message.empty()) s->brief += "; " + cf.message;
}

void CalibratePaper(const CalibrateOptions& options, const ObservationSet& set,
                    CalibrationRecord* record, CalibrateSummary* s) {
  PaperFlowSummary ps;
  EstimatePaperFlow(internal::PaperFlowOnThreads(options.refine), set, &record->calibration, &ps);
  record->iterations = ps.passes;
  record->paper_flow = PaperFlowRecord{ps.converged, ps.message, ps.diverged};
  s->brief = ps.BriefReport();
}

RefinementRecord RecordOfRefinement(const RefineOptions& ro, const RefineResult& result,
                                    const RefineSummary& rs) {
  RefinementRecord f;
  f.loss = LossTypeName(ro.loss);
  f.sigma_arcsec = ro.sigma_arcsec;
  f.sigma_range = ro.sigma_range;
  f.summary = rs;
  f.correlation = result.correlation;
  return f;
}

void CalibrateCeres(const CalibrateOptions& options, const ObservationSet& set,
                    CalibrationRecord* record, CalibrateSummary* s) {
  RefineOptions ro = options.refine;
  if (options.select_terms) {
    record->term_selection = SelectTerms(options.refine, set, options.term_selection);
    ro.terms = record->term_selection->selected;
  }
  // Cross-validation: its folds first (a training set and the full fit's residuals are then not
  // in memory together), scored on the full fit's inliers: it needs their flags.
  const bool cross_validate = options.cross_validate_folds > 0;
  HeldOutPredictions held_out;
  if (cross_validate) {
    CrossValidationOptions cv;
    cv.folds = options.cross_validate_folds;
    cv.num_threads = options.refine.num_threads;
    held_out = PredictHeldOut(ro, set, cv);
  }
  ro.compute_residuals = options.include_residuals || cross_validate;
  RefineResult result;
  RefineSummary rs;
  Refine(ro, set, &result, &rs);
  if (cross_validate) {
    record->cross_validation = ScoreCrossValidation(held_out, ro, set, result, rs);
    if (!options.include_residuals) result.residuals.clear();
  }
  record->calibration = result.calibration;
  record->has_sigma = true;
  for (int k = 0; k < kNumParameters; ++k)
    record->sigma[k] = ParameterSigma{result.sigma[k], result.sigma_reason[k]};
  record->covariance = result.covariance;
  if (result.full_covariance.size() > 0) {
    record->full_covariance = result.full_covariance;
    record->full_covariance_names = result.full_covariance_names;
  }
  record->terms = result.terms;
  record->refinement = RecordOfRefinement(ro, result, rs);
  record->rms_az_deg = result.statistics.rms_az_deg;
  record->rms_el_deg = result.statistics.rms_el_deg;
  record->sky_rms_arcsec = result.statistics.sky_rms_arcsec;
  record->residuals = std::move(result.residuals);
  s->brief = rs.BriefReport();
  s->full = rs.FullReport();
}

// The residuals and statistics of a closed-form or paper-flow calibration.
void FillResiduals(const CalibrateOptions& options, const ObservationSet& set,
                   CalibrationRecord* record) {
  ResidualStatistics stats;
  const int threads = options.refine.num_threads;
  if (options.include_residuals) {
    record->residuals = ComputeResiduals(record->calibration, set, &stats, threads);
  } else {
    stats = ComputeResidualStatistics(record->calibration, set, nullptr, threads);
  }
  record->rms_az_deg = stats.rms_az_deg;
  record->rms_el_deg = stats.rms_el_deg;
  record->sky_rms_arcsec = stats.sky_rms_arcsec;
}

}  // namespace

void Calibrate(const CalibrateOptions& options, const ObservationSet& set,
               CalibrationRecord* record, CalibrateSummary* summary) {
  CalibrateSummary local;
  CalibrateSummary* s = summary ? summary : &local;
  *s = CalibrateSummary();
  *record = CalibrationRecord();
  record->method = MethodName(options.method);
  record->length_unit = set.length_unit;
  record->num_observations = set.size();
  record->options = RecordedCalibrateOptions(options);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  switch (options.method) {
    case Method::kSvd:
      CalibrateSvd(options, set, record, s);
      break;
    case Method::kPaper:
      CalibratePaper(options, set, record, s);
      break;
    case Method::kCeres:
      CalibrateCeres(options, set, record, s);
      break;
  }
  s->seconds = elapsed();
  if (options.method != Method::kCeres) FillResiduals(options, set, record);
  record->unusable_reasons = internal::UnusableReasons(*record, set);
  internal::PredictPointingError(set, record);
  record->usable = record->unusable_reasons.empty();
  s->usable = record->usable;
  // The residuals are those of the set's observations, in order: their ids are the set's.
  if (!record->residuals.empty()) record->residual_ids = set.ids;
}

}  // namespace eocal
