#include "eocal/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace eocal {

const char* MethodName(Method method) {
  switch (method) {
    case Method::kSvd:
      return "svd";
    case Method::kPaper:
      return "paper";
    case Method::kCeres:
      return "ceres";
  }
  return "?";
}

bool ParseMethod(const std::string& name, Method* method) {
  for (Method m : {Method::kSvd, Method::kPaper, Method::kCeres}) {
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
    case Method::kCeres: {
      RefineOptions ro = options.refine;
      ro.closed_form = options.closed_form;
      ro.compute_residuals = options.include_residuals;
      RefineResult result;
      RefineSummary rs;
      Refine(ro, set, &result, &rs);
      record->calibration = result.calibration;
      record->has_sigma = true;
      for (int k = 0; k < kNumParameters; ++k) {
        record->sigma[k].value = result.sigma[k];
        record->sigma[k].reason = result.sigma_reason[k];
      }
      record->covariance = result.covariance;
      if (std::any_of(ro.terms.begin(), ro.terms.end(), [](bool b) { return b; }) ||
          ro.range_constant || ro.range_scale) {
        nlohmann::ordered_json terms = nlohmann::ordered_json::object();
        for (int k = 0; k < kNumAxisTerms; ++k) {
          if (!ro.terms[k]) continue;
          nlohmann::ordered_json t;
          t["value_arcsec"] = result.calibration.terms.arcsec[k];
          t["sigma_arcsec"] = result.term_sigma_arcsec[k]
                                  ? nlohmann::ordered_json(*result.term_sigma_arcsec[k])
                                  : nlohmann::ordered_json(nullptr);
          if (!result.term_sigma_arcsec[k]) t["sigma_null_reason"] = result.term_sigma_reason[k];
          if (result.term_sigma_arcsec[k] && *result.term_sigma_arcsec[k] > 0)
            t["t_statistic"] = result.calibration.terms.arcsec[k] / *result.term_sigma_arcsec[k];
          terms[AxisTermName(k)] = t;
        }
        const double range_values[2] = {result.calibration.range_terms.constant_m,
                                        result.calibration.range_terms.scale_ppm};
        const char* range_names[2] = {"RC", "RS"};
        const char* range_units[2] = {"m", "ppm"};
        for (int k = 0; k < 2; ++k) {
          if (!(k == 0 ? ro.range_constant : ro.range_scale)) continue;
          nlohmann::ordered_json t;
          t[std::string("value_") + range_units[k]] = range_values[k];
          t[std::string("sigma_") + range_units[k]] =
              result.range_term_sigma[k] ? nlohmann::ordered_json(*result.range_term_sigma[k])
                                         : nlohmann::ordered_json(nullptr);
          if (!result.range_term_sigma[k])
            t["sigma_null_reason"] = result.range_term_sigma_reason[k];
          terms[range_names[k]] = t;
        }
        record->extra["terms"] = terms;
      }
      s->brief = rs.BriefReport();
      s->full = rs.FullReport();
      s->usable = rs.IsSolutionUsable();
      nlohmann::ordered_json ident;
      ident["determined"] = rs.IsFullyDetermined();
      ident["rank"] = rs.rank;
      ident["num_free_parameters"] = rs.num_free_parameters;
      ident["undetermined"] = rs.undetermined;
      ident["not_determined_in_practice"] = rs.weakly_determined;
      record->extra["identifiability"] = ident;
      nlohmann::ordered_json fit;
      fit["loss"] = LossTypeName(ro.loss);
      fit["sigma_arcsec"] = ro.sigma_arcsec;
      fit["sigma_range"] = ro.sigma_range;
      fit["converged"] = rs.converged;
      fit["termination"] = rs.termination;
      fit["initial_guess"] = rs.initial_guess;
      fit["initial_cost"] = rs.initial_cost;
      fit["final_cost"] = rs.final_cost;
      fit["iterations"] = rs.num_iterations;
      fit["num_residuals"] = rs.num_residuals;
      fit["redundancy"] = rs.redundancy;
      fit["variance_factor"] = rs.variance_factor;
      fit["num_outliers"] = rs.num_outliers;
      fit["seconds"] = rs.seconds;
      fit["iteration_costs"] = rs.iteration_costs;
      fit["warnings"] = rs.warnings;
      fit["population_sd_arcsec"] = std::isfinite(rs.population_sd_arcsec)
                                        ? nlohmann::ordered_json(rs.population_sd_arcsec)
                                        : nlohmann::ordered_json(nullptr);
      record->extra["refinement"] = fit;
      nlohmann::ordered_json corr = nlohmann::ordered_json::array();
      for (int a = 0; a < kNumParameters; ++a) {
        nlohmann::ordered_json row = nlohmann::ordered_json::array();
        for (int b = 0; b < kNumParameters; ++b) {
          const double c = result.correlation(a, b);
          row.push_back(std::isfinite(c) ? nlohmann::ordered_json(c)
                                         : nlohmann::ordered_json(nullptr));
        }
        corr.push_back(row);
      }
      record->extra["correlation"] = corr;
      std::vector<ObservationResidual> residuals = std::move(result.residuals);
      record->rms_az_deg = result.statistics.rms_az_deg;
      record->rms_el_deg = result.statistics.rms_el_deg;
      record->sky_rms_arcsec = result.statistics.sky_rms_arcsec;
      if (options.include_residuals) record->residuals = std::move(residuals);
      s->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return;
    }
  }
  s->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ResidualStatistics stats;
  std::vector<ObservationResidual> residuals;
  if (options.include_residuals) {
    residuals = ComputeResiduals(record->calibration, set, &stats);
  } else {
    stats = ComputeResidualStatistics(record->calibration, set);
  }
  record->rms_az_deg = stats.rms_az_deg;
  record->rms_el_deg = stats.rms_el_deg;
  record->sky_rms_arcsec = stats.sky_rms_arcsec;
  if (options.include_residuals) record->residuals = std::move(residuals);
}

}  // namespace eocal
