#include "eocal/cross_validation.h"

#include <glog/logging.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "base/parallel.h"
#include "base/unique_ids.h"
#include "eocal/angles.h"
#include "eocal/error.h"
#include "eocal/localization.h"
#include "eocal/residuals.h"
#include "model/pointing_variance.h"

namespace eocal {
namespace {

// The group of every observation (-1: masked): its own, or, when ids repeat, that of the first
// observation with its id. The ids are compared as views into the set's list, through an
// open-addressing table of first indices (no copy of an id; none at all when no id repeats).
std::vector<int> GroupObservations(const ObservationSet& set, int num_threads, int* num_groups) {
  const int n = set.size();
  const bool repeats = internal::FindFirstRepeatedId(set.ids, num_threads).later >= 0;
  std::vector<int> first;  // slot -> the first observation with the id hashed there, or -1
  if (repeats) {
    size_t slots = 1;
    while (slots < 2 * set.ids.size()) slots <<= 1;
    first.assign(slots, -1);
  }
  const size_t last_slot = first.empty() ? 0 : first.size() - 1;
  std::vector<int> group(n, -1);
  int groups = 0;
  for (int i = 0; i < n; ++i) {
    if (set.observations[i].masked()) continue;
    const std::string_view id = set.id(i);
    if (!repeats || id.empty()) {
      group[i] = groups++;
      continue;
    }
    size_t slot = std::hash<std::string_view>()(id) & last_slot;
    while (first[slot] >= 0 && set.id(first[slot]) != id) slot = (slot + 1) & last_slot;
    if (first[slot] < 0) {
      first[slot] = i;
      group[i] = groups++;
    } else {
      group[i] = group[first[slot]];
    }
  }
  *num_groups = groups;
  return group;
}

// The fold of every observation (-1: masked): the groups in a random order, dealt to the folds
// in turn (sizes differ by at most one).
std::vector<int> AssignFolds(const ObservationSet& set, const CrossValidationOptions& cv,
                             int* num_groups) {
  std::vector<int> fold = GroupObservations(set, cv.num_threads, num_groups);
  const int groups = *num_groups;
  if (cv.folds < 2)
    throw Error("cross-validation needs at least 2 folds", "give --cross_validate=K with K >= 2");
  if (cv.folds > groups)
    throw Error("cross-validation with " + std::to_string(cv.folds) +
                    " folds, but the survey has " + std::to_string(groups) +
                    " targets (observations, or ids when repeated)",
                "give at most " + std::to_string(groups) + " folds (that many is leave-one-out)");
  std::vector<int> order(groups);
  for (int g = 0; g < groups; ++g) order[g] = g;
  std::mt19937_64 rng(cv.seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<int> fold_of_group(groups);
  for (int k = 0; k < groups; ++k) fold_of_group[order[k]] = k % cv.folds;
  for (int& f : fold)
    if (f >= 0) f = fold_of_group[f];
  return fold;
}

// The training set of fold k: the observations of the other folds (none masked).
ObservationSet TrainingSet(const ObservationSet& set, const std::vector<int>& fold, int k) {
  std::vector<char> keep(fold.size());
  for (size_t i = 0; i < fold.size(); ++i) keep[i] = fold[i] >= 0 && fold[i] != k;
  return set.Subset(keep);
}

// On-sky errors (arcsec) of one residual: dA cos E at the target's elevation, dE.
HeldOutPredictions::SkyError SkyErrorOf(const ObservationResidual& r, const Observation& o,
                                        AzimuthConvention c) {
  const double el = AzElFromVector(o.target_in_local, c).el_deg;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return {static_cast<float>(r.az_deg * std::cos(DegToRad(el)) * 3600.0),
          static_cast<float>(r.el_deg * 3600.0), nan, nan};
}

// The float's shortest decimal as a double (8.956358, not 8.956357955932617): its digits are all
// it knows.
double ShortestDouble(float x) {
  char text[32];
  const std::to_chars_result end = std::to_chars(text, text + sizeof(text), x);
  double d = x;
  std::from_chars(text, end.ptr, d);
  return d;
}

PredictionErrors ErrorsOf(std::vector<float>* v) {
  PredictionErrors e;
  if (v->empty()) return e;
  double ss = 0.0;
  for (float& x : *v) {
    ss += static_cast<double>(x) * x;
    x = std::abs(x);
  }
  e.rms_arcsec = std::sqrt(ss / v->size());
  const size_t k = std::min(v->size() - 1, static_cast<size_t>(std::ceil(0.95 * v->size())) - 1);
  std::nth_element(v->begin(), v->begin() + k, v->end());
  e.p95_arcsec = ShortestDouble((*v)[k]);
  return e;
}

// Sky errors per axis and combined, arcsec.
struct Errors {
  std::vector<float> az, el, total;
  void Add(HeldOutPredictions::SkyError e) {
    az.push_back(e.azimuth_arcsec);
    el.push_back(e.elevation_arcsec);
    total.push_back(std::hypot(e.azimuth_arcsec, e.elevation_arcsec));
  }
  void Into(PredictionErrors* a, PredictionErrors* e, PredictionErrors* t) {
    *a = ErrorsOf(&az);
    *e = ErrorsOf(&el);
    *t = ErrorsOf(&total);
  }
};

}  // namespace

HeldOutPredictions PredictHeldOut(const RefineOptions& options, const ObservationSet& set,
                                  const CrossValidationOptions& cv) {
  HeldOutPredictions out;
  const std::vector<int> fold = AssignFolds(set, cv, &out.num_groups);
  out.folds = cv.folds;
  const int n = set.size();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.sky_errors.assign(n, {nan, nan, nan, nan});
  std::vector<char> fold_failed(cv.folds, 0);
  const bool parallel_folds = n <= CrossValidationOptions::kParallelFoldsMaxObservations;
  RefineOptions fold_options = options;
  fold_options.num_threads = parallel_folds ? 1 : std::max(1, cv.num_threads);
  fold_options.compute_residuals = false;  // the fold's outlier handling is the full fit's
  const int threads = parallel_folds ? std::max(1, std::min(cv.num_threads, cv.folds)) : 1;
  internal::ParallelForEachIndex(cv.folds, threads, [&](int k) {
    try {
      RefineResult r;
      RefineSummary s;
      Refine(fold_options, TrainingSet(set, fold, k), &r, &s);
      const std::optional<ParameterCovariance> cov = internal::FiniteCovariance(r.covariance);
      for (int i = 0; i < n; ++i) {
        if (fold[i] != k) continue;
        // Angles only: predicted without the laser range, as the fit's residuals are.
        Observation o = set.observations[i];
        if (!options.use_ranges) o.gimbal_range = std::nan("");
        double cos_el = 1.0;
        HeldOutPredictions::SkyError& e = out.sky_errors[i];
        e = SkyErrorOf(ResidualOf(r.calibration, o, &cos_el), o, set.convention);
        const auto [var_az, var_el] = internal::SkyPointingVariance(r.calibration, cov, o);
        e.azimuth_variance_arcsec2 = static_cast<float>(var_az * 3600.0 * 3600.0);
        e.elevation_variance_arcsec2 = static_cast<float>(var_el * 3600.0 * 3600.0);
      }
    } catch (const Error&) {
      fold_failed[k] = 1;  // e.g. a fold that leaves too few targets
    }
  });
  out.failed_folds = static_cast<int>(std::count(fold_failed.begin(), fold_failed.end(), 1));
  return out;
}

CrossValidationResult ScoreCrossValidation(const HeldOutPredictions& held_out,
                                           const RefineOptions& options, const ObservationSet& set,
                                           const RefineResult& full,
                                           const RefineSummary& full_summary) {
  CHECK_EQ(held_out.sky_errors.size(), set.observations.size()) << "held out from another set";
  CrossValidationResult out;
  out.folds = held_out.folds;
  out.num_groups = held_out.num_groups;
  out.failed_folds = held_out.failed_folds;
  Errors cv_errors, fit_errors;
  double pred_az = 0.0, pred_el = 0.0;
  const double noise_arcsec2 = full_summary.variance_factor * std::pow(options.sigma_arcsec, 2);
  const std::optional<ParameterCovariance> cov = internal::FiniteCovariance(full.covariance);
  const int n = set.size();
  for (int i = 0; i < n; ++i) {
    // Predicted: the full fit's inliers (a blunder's prediction error says nothing of the model).
    const HeldOutPredictions::SkyError held = held_out.sky_errors[i];
    if (std::isnan(held.azimuth_arcsec)) continue;
    if (!full.residuals.empty() && full.residuals[i].outlier) continue;
    const Observation& o = set.observations[i];
    cv_errors.Add(held);
    if (!full.residuals.empty()) fit_errors.Add(SkyErrorOf(full.residuals[i], o, set.convention));
    // The fold's uncertainty at the held-out direction; the full fit's when the fold has none.
    double var_az = held.azimuth_variance_arcsec2, var_el = held.elevation_variance_arcsec2;
    if (std::isnan(var_az) || std::isnan(var_el)) {
      std::tie(var_az, var_el) = internal::SkyPointingVariance(full.calibration, cov, o);
      var_az *= 3600.0 * 3600.0, var_el *= 3600.0 * 3600.0;
    }
    pred_az += noise_arcsec2 + (std::isnan(var_az) ? 0.0 : var_az);
    pred_el += noise_arcsec2 + (std::isnan(var_el) ? 0.0 : var_el);
    ++out.num_predicted;
  }
  cv_errors.Into(&out.azimuth, &out.elevation, &out.total);
  fit_errors.Into(&out.fit_azimuth, &out.fit_elevation, &out.fit_total);
  if (out.num_predicted > 0) {
    out.predicted_azimuth_arcsec = std::sqrt(pred_az / out.num_predicted);
    out.predicted_elevation_arcsec = std::sqrt(pred_el / out.num_predicted);
  }
  return out;
}

CrossValidationResult CrossValidate(const RefineOptions& options, const ObservationSet& set,
                                    const RefineResult& full, const RefineSummary& full_summary,
                                    const CrossValidationOptions& cv) {
  return ScoreCrossValidation(PredictHeldOut(options, set, cv), options, set, full, full_summary);
}

}  // namespace eocal
