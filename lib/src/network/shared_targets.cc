// One tracker's survey with shared targets (shared_targets.h): calibrate's options mapped onto the
// network adjustment of one tracker, and its record.
#include "eocal/shared_targets.h"

#include <algorithm>
#include <cmath>

namespace eocal {

const std::vector<std::string>& SharedTargetsOptionNames() {
  static const std::vector<std::string> names = {
      "method",       "loss",           "loss_scale_arcsec",
      "sigma_arcsec", "sigma_range_m",  "use_ranges",
      "refit",        "max_iterations", "threads",
      "residuals",    "w_test_alpha",   "test_power",
      "terms"};
  return names;
}

std::optional<InertOption> FindOptionInertWithTargets(const CalibrateOptions& options,
                                                      const std::vector<std::string>& given) {
  const std::vector<std::string>& acting = SharedTargetsOptionNames();
  for (const std::string& name : given)
    if (std::find(acting.begin(), acting.end(), name) == acting.end())
      return InertOption{name,
                         "targets",
                         "",
                         "",
                         "",
                         "the shared targets' adjustment fits the 7 parameters and the rigorous "
                         "terms with the loss, the sigmas and the outlier verdict only",
                         "drop it, or give the references in the observations (ref_* columns) "
                         "without a targets file"};
  if (options.select_terms)
    return InertOption{"terms",
                       "targets",
                       "",
                       "",
                       "",
                       "the shared targets' adjustment fits the terms listed; it does not choose "
                       "them (terms auto)",
                       "list the terms (CA NPAE TF TX RC RS), or choose them without a targets "
                       "file"};
  // The network's rule on terms (the convention's part is the survey's, checked when it is read).
  const std::string problem =
      NetworkTermsProblem(options.refine.terms, AzimuthConvention::kNorthClockwise);
  if (!problem.empty())
    return InertOption{
        "terms", "targets", "", "", "", problem, "fit the rigorous terms CA NPAE TF TX RC RS"};
  if (options.method != Method::kCeres)
    return InertOption{"method",
                       "targets",
                       "",
                       "",
                       "",
                       "the shared targets are adjusted with the tracker's 7 parameters, as the "
                       "ceres refinement fits them",
                       "use method ceres (the default)"};
  return std::nullopt;
}

NetworkTracker SurveyTracker(const CalibrateOptions& options, AzimuthConvention convention) {
  NetworkTracker tracker;
  tracker.name = "tracker";
  tracker.convention = convention;
  tracker.sigma_arcsec = options.refine.sigma_arcsec;
  tracker.sigma_range = options.refine.sigma_range;
  tracker.terms = options.refine.terms;
  return tracker;
}

NetworkOptions NetworkOptionsOf(const CalibrateOptions& options) {
  const RefineOptions& r = options.refine;
  NetworkOptions n;
  n.loss = r.loss;
  n.loss_scale = r.loss_scale_arcsec > 0.0 ? r.loss_scale_arcsec / r.sigma_arcsec : 3.0;
  n.max_iterations = r.max_iterations;
  n.num_threads = r.num_threads;
  n.global_test_alpha = r.global_test_alpha;
  n.w_test_alpha = r.w_test_alpha;
  n.test_power = r.test_power;
  n.refit_without_outliers = r.refit_without_outliers && r.loss != LossType::kNone;
  return n;
}

SharedTargetsCalibration CalibrateWithTargets(const CalibrateOptions& options, Network survey) {
  if (!options.refine.use_ranges)
    for (NetworkObservation& o : survey.observations) o.gimbal_range = std::nan("");
  SharedTargetsCalibration out;
  out.result = AdjustNetwork(survey, NetworkOptionsOf(options));
  out.record = TrackerRecord(survey, out.result, 0, options.include_residuals);
  // The options that acted (and change the result), in the table's order.
  const std::vector<std::string>& acting = SharedTargetsOptionNames();
  for (const auto& option : RecordedCalibrateOptions(options))
    if (std::find(acting.begin(), acting.end(), option.first) != acting.end())
      out.record.options.push_back(option);
  return out;
}

}  // namespace eocal
