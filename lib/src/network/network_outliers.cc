// The one outlier verdict of the network's readings (network_outliers.h): a solution's
// classification against Baarda's critical value, the layout of its inliers, and the
// least-squares refit until the set is stable.
#include "network/network_outliers.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "base/parallel.h"
#include "eocal/angles.h"
#include "estimation/robust_scale.h"

namespace eocal {
namespace internal {
namespace {

// Whether target j is determined in the fit of `layout`: known in it, or by
// CheckNetworkDetermined()'s rule for an unknown target (two trackers, or one with a range).
bool TargetDetermined(const Network& network, const NetworkLayout& layout, int j) {
  if (KnownInFit(layout, network.targets[j], j)) return true;
  std::set<int> trackers;
  for (int i : layout.of_target[j]) {
    const NetworkObservation& o = network.observations[i];
    if (std::isfinite(o.gimbal_range)) return true;
    trackers.insert(o.tracker);
  }
  return trackers.size() >= 2;
}

int KnownReadings(const Network& network, const NetworkLayout& layout, int k) {
  int known = 0;
  for (int i : layout.of_tracker[k]) {
    const int j = network.observations[i].target;
    known += KnownInFit(layout, network.targets[j], j);
  }
  return known;
}

// Puts target j's flagged prior back into *layout, counted in *kept.
void PutBackPrior(int j, NetworkLayout* layout, int* kept) {
  if (!layout->prior_out[j]) return;
  layout->prior_out[j] = 0;
  ++*kept;
}

// Puts back into *layout the flagged readings of `all` that `keep` selects, counted in *kept.
template <typename Keep>
void PutBack(const Network& network, const std::vector<int>& readings,
             const std::vector<char>& flagged, Keep keep, NetworkLayout* layout, int* kept) {
  for (int i : readings) {
    if (!flagged[i] || !keep(i)) continue;
    const NetworkObservation& o = network.observations[i];
    std::vector<int>& of_target = layout->of_target[o.target];
    std::vector<int>& of_tracker = layout->of_tracker[o.tracker];
    if (std::find(of_target.begin(), of_target.end(), i) != of_target.end()) continue;
    of_target.insert(std::upper_bound(of_target.begin(), of_target.end(), i), i);
    of_tracker.insert(std::upper_bound(of_tracker.begin(), of_tracker.end(), i), i);
    ++*kept;
  }
}

}  // namespace

WTestCritical NetworkCriticalValue(const Network& network, const NetworkOptions& options,
                                   const NetworkLayout& layout,
                                   const std::vector<PointingObservation>& observations) {
  int components = 0;
  for (const std::vector<int>& of_target : layout.of_target)
    for (int i : of_target) components += NumPointingResiduals(observations[i]);
  // A survey prior is tested when readings see its target (unseen, its redundancy is 0).
  for (size_t j = 0; j < network.targets.size(); ++j)
    components += HasPrior(network.targets[j]) && !layout.of_target[j].empty() ? 3 : 0;
  return WTestCriticalValue(options.w_test_alpha, std::max(components, 1), options.test_power);
}

ReadingClassification ClassifyReadings(const SchurProblem& all,
                                       const std::vector<TrackerFrame>& frames,
                                       const std::vector<TargetBlock>& targets, double threshold,
                                       std::vector<NetworkReadingResidual>* residuals) {
  const int n = static_cast<int>(all.network->observations.size());
  std::vector<float> largest(n, 0.0f), sample(3 * static_cast<size_t>(n), NAN);
  residuals->assign(n, NetworkReadingResidual());
  for (int i = 0; i < n; ++i) (*residuals)[i].masked = all.network->observations[i].weight == 0.0;
  ParallelFor(static_cast<int>(targets.size()), all.num_threads, [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      for (int i : all.layout->of_target[j]) {
        ReadingRows rr;
        const PointingObservation& po = all.reading(i);
        LineariseReading(frames[all.network->observations[i].tracker], po, targets[j].position, &rr,
                         false);
        // As calibrate's (residuals.h): the target's direction minus the reading's, on the sky,
        // and the laser range minus the target's distance.
        NetworkReadingResidual& out = (*residuals)[i];
        out.az_arcsec = rr.r[0] / po.angle_scale * kArcsecPerRad;
        out.el_arcsec = rr.r[1] / po.angle_scale * kArcsecPerRad;
        if (rr.rows == 3) out.range = -rr.r[2] / po.range_scale;
        double sq = 0.0;
        for (int c = 0; c < rr.rows; ++c) {
          sq += rr.r[c] * rr.r[c];
          sample[3 * static_cast<size_t>(i) + c] = static_cast<float>(std::abs(rr.r[c]));
          largest[i] = std::max(largest[i], static_cast<float>(std::abs(rr.r[c])));
        }
        out.whitened_rms = std::sqrt(sq / rr.rows);
      }
    }
  });
  // The survey priors' whitened components, tested as the readings' are.
  const int m = static_cast<int>(targets.size());
  std::vector<float> prior_largest(m, -1.0f);
  for (int j = 0; j < m; ++j) {
    const NetworkTarget& t = all.network->targets[j];
    if (!HasPrior(t)) continue;
    const Eigen::Vector3d e =
        (targets[j].position - t.surveyed_in_site).cwiseQuotient(t.SigmaInSite()).cwiseAbs();
    prior_largest[j] = static_cast<float>(e.maxCoeff());
    for (int a = 0; a < 3; ++a) sample.push_back(static_cast<float>(e[a]));
  }
  ReadingClassification out;
  out.robust_scale = ScaleOfSample(sample);
  const double scale = std::max(out.robust_scale, 1.0);
  out.flagged.assign(n, 0);
  for (const std::vector<int>& of_target : all.layout->of_target) {
    for (int i : of_target) {
      out.flagged[i] = largest[i] / scale > threshold;
      out.num_flagged += out.flagged[i];
    }
  }
  out.prior_flagged.assign(m, 0);
  for (int j = 0; j < m; ++j) out.prior_flagged[j] = prior_largest[j] / scale > threshold;
  return out;
}

NetworkLayout InlierLayout(const Network& network, const NetworkLayout& all,
                           const ReadingClassification& c, int* kept, int* priors_kept) {
  const std::vector<char>& flagged = c.flagged;
  NetworkLayout layout;
  layout.of_target.resize(all.of_target.size());
  layout.of_tracker.resize(all.of_tracker.size());
  layout.prior_out = c.prior_flagged;
  for (size_t j = 0; j < all.of_target.size(); ++j)
    for (int i : all.of_target[j])
      if (!flagged[i]) layout.of_target[j].push_back(i);
  for (size_t k = 0; k < all.of_tracker.size(); ++k)
    for (int i : all.of_tracker[k])
      if (!flagged[i]) layout.of_tracker[k].push_back(i);
  *kept = *priors_kept = 0;
  const auto every = [](int) { return true; };
  for (size_t j = 0; j < all.of_target.size(); ++j) {
    const int t = static_cast<int>(j);
    if (!TargetDetermined(network, layout, t)) PutBackPrior(t, &layout, priors_kept);
    if (!TargetDetermined(network, layout, t))
      PutBack(network, all.of_target[j], flagged, every, &layout, kept);
  }
  const auto known = [&](int i) {
    const int j = network.observations[i].target;
    return KnownInFit(layout, network.targets[j], j);
  };
  for (size_t k = 0; k < all.of_tracker.size(); ++k) {
    if (KnownReadings(network, layout, static_cast<int>(k)) >= 3) continue;
    for (int i : all.of_tracker[k])
      PutBackPrior(network.observations[i].target, &layout, priors_kept);
    PutBack(network, all.of_tracker[k], flagged, known, &layout, kept);
  }
  return layout;
}

NetworkFit RefitWithoutOutliers(const Network& network, const NetworkOptions& options,
                                const NetworkLayout& all,
                                const std::vector<PointingObservation>& observations,
                                std::vector<TrackerTheta>* theta, std::vector<TargetBlock>* targets,
                                SolveMemory* memory, NetworkResult* result) {
  NetworkFit fit;
  fit.w_test = NetworkCriticalValue(network, options, all, observations);
  const SchurProblem p{
      &network, &all, &observations, nullptr, options.num_threads, TrackerBlockOf(network)};
  const double threshold = fit.w_test.critical_value;
  fit.classification =
      ClassifyReadings(p, FramesOf(network, *theta), *targets, threshold, &result->readings);
  if (!RefitsWithoutOutliers(options)) {  // the flagged readings and priors stay in the fit
    fit.layout = all;
    for (char f : fit.classification.flagged) fit.num_kept += f;
    for (char f : fit.classification.prior_flagged) fit.num_priors_kept += f;
    return fit;
  }
  NetworkOptions least_squares = options;
  least_squares.loss = LossType::kNone;
  const double initial_cost = result->initial_cost;
  int iterations = result->num_iterations;
  for (int round = 0; round < 3; ++round) {
    fit.layout =
        InlierLayout(network, all, fit.classification, &fit.num_kept, &fit.num_priors_kept);
    SolveNetworkWith(network, least_squares, fit.layout, observations, theta, targets, memory,
                     result);
    iterations += result->num_iterations;
    ReadingClassification next =
        ClassifyReadings(p, FramesOf(network, *theta), *targets, threshold, &result->readings);
    if (next.flagged == fit.classification.flagged &&
        next.prior_flagged == fit.classification.prior_flagged)
      break;
    if (round == 2) {  // keep the set the final solve used
      fit.warnings.push_back("the outlier set was still changing after 3 refits");
      break;
    }
    fit.classification = std::move(next);
  }
  result->initial_cost = initial_cost;
  result->num_iterations = iterations;
  return fit;
}

void JudgeReadings(const Network& network, const NetworkOptions& options, const NetworkFit& fit,
                   NetworkResult* result) {
  result->w_test = fit.w_test;
  result->robust_scale = fit.classification.robust_scale;
  result->warnings = fit.warnings;
  int in_fit = 0;
  for (size_t i = 0; i < result->readings.size(); ++i) {
    NetworkReadingResidual& r = result->readings[i];
    r.outlier = fit.classification.flagged[i];
    result->num_outliers += r.outlier;
    result->num_outliers_kept += r.outlier && r.in_fit;
    in_fit += r.in_fit;
  }
  std::string mis_surveyed;
  int left_out = 0;
  for (size_t j = 0; j < result->targets.size(); ++j) {
    NetworkTargetResult& t = result->targets[j];
    t.prior_in_fit = PriorInFit(fit.layout, network.targets[j], static_cast<int>(j));
    // Flagged by the classification (left out of the fit, or kept), or its w-test beyond the
    // critical value (false for NaN).
    t.mis_surveyed =
        fit.classification.prior_flagged[j] || std::abs(t.w) > fit.w_test.critical_value;
    if (!t.mis_surveyed) continue;
    left_out += !t.prior_in_fit;
    if (++result->num_mis_surveyed <= 5) mis_surveyed += " '" + network.targets[j].id + "'";
  }
  if (result->num_mis_surveyed > 0)
    result->warnings.push_back(
        std::to_string(result->num_mis_surveyed) +
        " known target(s) are not where their survey says (beyond the critical value):" +
        mis_surveyed + (result->num_mis_surveyed > 5 ? " ..." : "") + "; " +
        std::to_string(left_out) +
        " of them adjusted without their survey (from their readings, as unknown targets); "
        "survey them again, or leave their coordinates empty (unknown)");
  const int kept = result->num_outliers_kept;
  if (kept == 0) return;
  const bool robust = options.loss != LossType::kNone;
  result->warnings.push_back(
      std::to_string(kept) + " reading(s) look like outliers (beyond the critical value) but " +
      (!robust ? "the loss is 'none': they were kept in the fit; use a robust loss "
                 "(--loss=cauchy)"
       : !options.refit_without_outliers
           ? "the refit is off: they were kept in the fit"
           : "the network cannot do without them (an unknown target's second tracker or "
             "range, a tracker's third known target): they were kept in the fit"));
  if (!robust && kept > std::max(3.0, 0.005 * in_fit)) {
    result->residuals_look_non_normal = true;
    result->warnings.push_back(
        "the residuals are far from normal under a plain least-squares loss (" +
        std::to_string(kept) + " of " + std::to_string(in_fit) +
        " readings are outliers): the network is pulled by blunders and is not usable as is; "
        "use --loss=cauchy (the default)");
  }
}

}  // namespace internal
}  // namespace eocal
