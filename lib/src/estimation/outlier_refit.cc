#include "estimation/outlier_refit.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "eocal/statistics.h"
#include "estimation/pointing_cost.h"
#include "estimation/refine_messages.h"
#include "estimation/reliability.h"
#include "estimation/robust_scale.h"

namespace eocal {
namespace internal {
namespace {

bool IsRedescending(LossType loss) {
  return loss == LossType::kCauchy || loss == LossType::kArctan || loss == LossType::kTukey;
}

}  // namespace

Losses::Losses(const RefineOptions& options) {
  const double scale =
      (options.loss_scale_arcsec > 0.0 ? options.loss_scale_arcsec : 3.0 * options.sigma_arcsec) /
      options.sigma_arcsec;
  loss = MakeLoss(options.loss, scale);
  if (IsRedescending(options.loss)) huber = MakeLoss(LossType::kHuber, scale);
  robust = options.loss != LossType::kNone;
  refit = robust && options.refit_without_outliers;
}

void RobustSolve(const ProblemBuilder& builder, const PointingArray& obs, const Losses& losses,
                 const std::vector<bool>& fit, SolverState* state, SolveLog* log) {
  const int n = static_cast<int>(fit.size());
  const int stride = CoarseStride(n);
  if (stride == 1) {
    // Redescending losses start from a Huber solution, which has a single basin.
    if (losses.huber) builder.BuildAndSolve(state, fit, losses.huber.get(), log, true);
    // With the refit, the robust solve is not the last: RefitWithoutOutliers() continues from it.
    builder.BuildAndSolve(state, fit, losses.loss.get(), log, losses.refit);
    return;
  }
  // The coarse sample gathered into contiguous arrays, with its own problem builder (its blocks
  // group the same observations as blocks of every stride-th one of the whole set would).
  const std::unique_ptr<PointingArray> sample = GatherEvery(obs, stride);
  std::vector<bool> sample_fit(sample->size());
  for (size_t j = 0; j < sample->size(); ++j) sample_fit[j] = fit[j * stride];
  const ProblemBuilder coarse = builder.ForObservations(*sample);
  if (losses.huber) coarse.BuildAndSolve(state, sample_fit, losses.huber.get(), log, true);
  if (losses.refit) {
    coarse.BuildAndSolve(state, sample_fit, losses.loss.get(), log, true);
  } else {
    builder.BuildAndSolve(state, fit, losses.loss.get(), log, false);
  }
}

double RobustScaleFromRecord(const PointingArray& obs, AzimuthConvention convention,
                             const SolverState& state, const ceres::Problem& solved,
                             int num_threads, ResidualRecord* record) {
  CHECK_EQ(record->largest->size(), obs.size());
  std::vector<char> noted(obs.size(), 0);
  std::vector<ceres::ResidualBlockId> blocks;
  solved.GetResidualBlocks(&blocks);
  for (ceres::ResidualBlockId id : blocks) {
    const auto* cost =
        dynamic_cast<const BatchedPointingCost*>(solved.GetCostFunctionForResidualBlock(id));
    const int slot = cost == nullptr ? -1 : cost->RecordedSlotAt(state);
    if (slot < 0) continue;
    for (int i : cost->indices()) {
      if (slot == 1) record->TakeFromSlot1(i);
      noted[i] = 1;
    }
  }
  NoteResidualsAt(obs, convention, state, num_threads, &noted, record);
  return ScaleOfSample(record->sample);
}

double OutlierThreshold(const RefineOptions& options, const PointingArray& obs,
                        const std::vector<bool>& fit) {
  if (options.outlier_threshold > 0.0) return options.outlier_threshold;
  // The same count as the w-tests' (reliability.h).
  return WTestCriticalValue(options.w_test_alpha, std::max(NumTestedComponents(obs, fit), 1),
                            options.test_power)
      .critical_value;
}

int ClassifyOutliers(const RefineOptions& options, const PointingArray& obs,
                     AzimuthConvention convention, const SolverState& state,
                     const std::vector<bool>& fit, std::vector<bool>* use,
                     OutlierClassification* out, const ceres::Problem* solved,
                     ResidualRecord* record) {
  // The largest whitened residual components, divided in place by the scale (no second array
  // of a million).
  std::vector<double>& normalized = out->normalized_residual;
  const bool from_record = solved != nullptr && record != nullptr;
  if (from_record) CHECK_EQ(record->largest, &normalized);
  out->robust_scale =
      from_record
          ? RobustScaleFromRecord(obs, convention, state, *solved, options.num_threads, record)
          : RobustScale(obs, convention, state, options.num_threads, &normalized);
  if (record != nullptr) ++record->epoch;  // normalized below: no longer the raw record
  const double classify_scale = std::max(out->robust_scale, 1.0);
  int changed = 0;
  out->num_outliers = 0;
  for (size_t i = 0; i < obs.size(); ++i) {
    normalized[i] /= classify_scale;
    if (!fit[i]) {
      (*use)[i] = false;
      continue;
    }
    const bool inlier = normalized[i] <= out->threshold;
    changed += inlier != (*use)[i];
    (*use)[i] = inlier;
    out->num_outliers += !inlier;
  }
  return changed;
}

RefitOutcome RefitWithoutOutliers(const RefineOptions& options, const ProblemBuilder& builder,
                                  const Losses& losses, const PointingArray& obs,
                                  AzimuthConvention conv, const std::vector<bool>& fit,
                                  SolverState* state, SolveLog* log) {
  RefitOutcome r;
  r.use = fit;
  OutlierClassification& c = r.outliers;
  c.threshold = OutlierThreshold(options, obs, fit);
  int changed = ClassifyOutliers(options, obs, conv, *state, fit, &r.use, &c);
  const bool coarse = CoarseStride(static_cast<int>(obs.size())) > 1;
  if (!losses.refit || (c.num_outliers == 0 && !coarse)) {
    // Outliers (if any) are kept in the fit (JudgeOutliers() reports them).
    r.use = fit;
    // No outliers: the refit of the inliers is the least-squares fit of every observation,
    // from the robust solve (which stopped early for it).
    r.problem = losses.refit ? builder.BuildAndSolve(state, r.use, nullptr, log)
                             : builder.Build(state, r.use, losses.loss.get());
    return r;
  }
  // The refits' evaluation passes note each inlier's residuals, so that the classification after
  // a refit evaluates only the observations out of it (and any block whose last evaluation was
  // not at the solution).
  const auto record =
      std::make_shared<ResidualRecord>(&c.normalized_residual, static_cast<int>(obs.size()));
  for (int round = 0; round < 3; ++round) {
    r.problem = builder.BuildAndSolve(state, r.use, nullptr, log, false, record);
    if (changed == 0 && round > 0) break;
    const std::vector<bool> before = r.use;
    changed = ClassifyOutliers(options, obs, conv, *state, fit, &r.use, &c, r.problem.get(),
                               record.get());
    if (changed == 0) break;
    if (round == 2) {
      r.use = before;  // keep the set the final solve used
      c.warnings.push_back(OutlierSetChangingWarning());
    }
  }
  // The returned problem is evaluated again (the covariance): the normalized residuals stay.
  record->open = false;
  // The reported flags are those of the set the final solve used.
  c.num_outliers = 0;
  for (size_t i = 0; i < r.use.size(); ++i) c.num_outliers += fit[i] && !r.use[i];
  return r;
}

OutlierVerdict JudgeOutliers(const FinalFitFlags& f) {
  const std::vector<bool>& fittable = *f.fittable;
  const std::vector<bool>& use = *f.use;
  const OutlierClassification& c = *f.classification;
  OutlierVerdict v;
  v.is_outlier.assign(fittable.size(), false);
  for (size_t i = 0; i < fittable.size(); ++i) {
    if (!fittable[i]) continue;  // masked: neither fitted nor an outlier
    // Without the refit the classification's flags stay in the fit.
    const bool kept_flagged = use[i] && !f.refit && c.normalized_residual[i] > c.threshold;
    v.is_outlier[i] = !use[i] || kept_flagged;
    v.num_kept += kept_flagged;
    v.num_outliers += v.is_outlier[i];
  }
  if (f.robust || v.num_kept == 0) return v;
  v.warnings.push_back(OutliersKeptWarning(v.num_kept));
  const int n = static_cast<int>(std::count(fittable.begin(), fittable.end(), true));
  if (v.num_kept > std::max(3.0, 0.005 * n)) {
    v.residuals_look_non_normal = true;
    v.warnings.push_back(NonNormalResidualsWarning(v.num_kept, n));
  }
  return v;
}

}  // namespace internal
}  // namespace eocal
