#include "eocal/cross_validation.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "eocal/angles.h"
#include "eocal/error.h"
#include "eocal/localization.h"
#include "eocal/residuals.h"

namespace eocal {
namespace {

// The fold of every observation (-1: masked), groups by id when ids repeat.
std::vector<int> AssignFolds(const ObservationSet& set, const CrossValidationOptions& cv,
                             int* num_groups) {
  const int n = set.size();
  std::vector<int> group(n, -1);
  std::map<std::string, int> by_id;
  int groups = 0;
  for (int i = 0; i < n; ++i) {
    const Observation& o = set.observations[i];
    if (o.masked()) continue;
    const std::string_view id = set.id(i);
    if (id.empty()) {
      group[i] = groups++;
      continue;
    }
    const auto [it, inserted] = by_id.emplace(id, groups);
    if (inserted) ++groups;
    group[i] = it->second;
  }
  *num_groups = groups;
  if (cv.folds < 2)
    throw Error("cross-validation needs at least 2 folds", "give --cross_validate=K with K >= 2");
  if (cv.folds > groups)
    throw Error("cross-validation with " + std::to_string(cv.folds) +
                    " folds, but the survey has " + std::to_string(groups) +
                    " targets (observations, or ids when repeated)",
                "give at most " + std::to_string(groups) + " folds (that many is leave-one-out)");
  // Groups in a random order, dealt to the folds in turn: sizes differ by at most one.
  std::vector<int> order(groups);
  for (int g = 0; g < groups; ++g) order[g] = g;
  std::mt19937_64 rng(cv.seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<int> fold_of_group(groups);
  for (int k = 0; k < groups; ++k) fold_of_group[order[k]] = k % cv.folds;
  std::vector<int> fold(n, -1);
  for (int i = 0; i < n; ++i)
    if (group[i] >= 0) fold[i] = fold_of_group[group[i]];
  return fold;
}

// On-sky errors (arcsec) of one residual.
void SkyErrors(const ObservationResidual& r, const Observation& o, AzimuthConvention c, double* da,
               double* de) {
  const double el = AzElFromVector(o.target_in_local, c).el_deg;
  *da = r.az_deg * std::cos(DegToRad(el)) * 3600.0;
  *de = r.el_deg * 3600.0;
}

PredictionErrors ErrorsOf(std::vector<double> v) {
  PredictionErrors e;
  if (v.empty()) return e;
  double ss = 0.0;
  for (double& x : v) {
    ss += x * x;
    x = std::abs(x);
  }
  e.rms_arcsec = std::sqrt(ss / v.size());
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::ceil(0.95 * v.size())) - 1);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  e.p95_arcsec = v[k];
  return e;
}

struct Errors {
  std::vector<double> az, el, total;
  void Add(double da, double de) {
    az.push_back(da);
    el.push_back(de);
    total.push_back(std::hypot(da, de));
  }
};

}  // namespace

CrossValidationResult CrossValidate(const RefineOptions& options, const ObservationSet& set,
                                    const RefineResult& full, const RefineSummary& full_summary,
                                    const CrossValidationOptions& cv) {
  CrossValidationResult out;
  const std::vector<int> fold = AssignFolds(set, cv, &out.num_groups);
  out.folds = cv.folds;
  const int n = set.size();
  // Predicted: the full fit's inliers (a blunder's prediction error says nothing of the model).
  std::vector<bool> predicted(n, false);
  for (int i = 0; i < n; ++i)
    predicted[i] = fold[i] >= 0 && (full.residuals.empty() || !full.residuals[i].outlier);
  // Each held-out observation's angle residuals at its fold's calibration (deg).
  std::vector<std::array<double, 2>> held_out(n, {0.0, 0.0});
  std::vector<bool> fold_failed(cv.folds, false);
  const bool parallel_folds = n <= CrossValidationOptions::kParallelFoldsMaxObservations;
  RefineOptions fold_options = options;
  fold_options.num_threads = parallel_folds ? 1 : std::max(1, cv.num_threads);
  fold_options.compute_residuals = false;
  fold_options.data_snooping = false;
  std::atomic<int> next{0};
  auto work = [&] {
    for (int k = next++; k < cv.folds; k = next++) {
      // The observations without their ids (the fit does not read them), the fold masked.
      ObservationSet training;
      training.observations = set.observations;
      training.convention = set.convention;
      training.source_name = set.source_name;
      for (int i = 0; i < n; ++i)
        if (fold[i] == k) training.observations[i].weight = 0.0;  // masked: left out of the fit
      try {
        RefineResult r;
        RefineSummary s;
        Refine(fold_options, training, &r, &s);
        for (int i = 0; i < n; ++i) {
          if (fold[i] != k) continue;
          double cos_el = 1.0;
          const ObservationResidual res = ResidualOf(r.calibration, set.observations[i], &cos_el);
          held_out[i] = {res.az_deg, res.el_deg};
        }
      } catch (const Error&) {
        fold_failed[k] = true;  // e.g. a fold that leaves too few targets
      }
    }
  };
  const int threads = parallel_folds ? std::max(1, std::min(cv.num_threads, cv.folds)) : 1;
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  out.failed_folds = static_cast<int>(std::count(fold_failed.begin(), fold_failed.end(), true));

  Errors cv_errors, fit_errors;
  double pred_az = 0.0, pred_el = 0.0;
  const double noise_deg2 = full_summary.variance_factor * std::pow(options.sigma_arcsec / 3600, 2);
  // Fixed parameters (NaN rows) have no uncertainty; an undetermined one leaves no prediction.
  std::optional<ParameterCovariance> cov;
  if (full.covariance.array().isFinite().any())
    cov = full.covariance.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; });
  for (int i = 0; i < n; ++i) {
    if (!predicted[i] || fold_failed[fold[i]]) continue;
    const Observation& o = set.observations[i];
    double da = 0.0, de = 0.0;
    ObservationResidual held;
    held.az_deg = held_out[i][0], held.el_deg = held_out[i][1];
    SkyErrors(held, o, set.convention, &da, &de);
    cv_errors.Add(da, de);
    if (!full.residuals.empty()) {
      SkyErrors(full.residuals[i], o, set.convention, &da, &de);
      fit_errors.Add(da, de);
    }
    const GuidanceCommand g = o.reference_is_direction
                                  ? PointAtDirection(full.calibration, cov, o.target_in_local)
                                  : PointAtTarget(full.calibration, cov, o.target_in_local);
    const double cos_el = std::cos(DegToRad(g.command.el_deg));
    const double var_az = g.covariance ? (*g.covariance)(0, 0) : 0.0;
    const double var_el = g.covariance ? (*g.covariance)(1, 1) : 0.0;
    pred_az += noise_deg2 + var_az * cos_el * cos_el;
    pred_el += noise_deg2 + var_el;
    ++out.num_predicted;
  }
  out.azimuth = ErrorsOf(cv_errors.az);
  out.elevation = ErrorsOf(cv_errors.el);
  out.total = ErrorsOf(cv_errors.total);
  out.fit_azimuth = ErrorsOf(fit_errors.az);
  out.fit_elevation = ErrorsOf(fit_errors.el);
  out.fit_total = ErrorsOf(fit_errors.total);
  if (out.num_predicted > 0) {
    out.predicted_azimuth_arcsec = std::sqrt(pred_az / out.num_predicted) * 3600;
    out.predicted_elevation_arcsec = std::sqrt(pred_el / out.num_predicted) * 3600;
  }
  return out;
}

}  // namespace eocal
