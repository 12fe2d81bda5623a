#include "estimation/initial_guess.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "eocal/paper_flow.h"
#include "estimation/point_batch.h"
#include "estimation/robust_scale.h"

namespace eocal {
namespace internal {
namespace {

// Direction-only closed form (rotation only, Wahba): the kept observations as unit vectors.
void DirectionsClosedForm(const ClosedFormOptions& options, const ObservationSet& set,
                          const PointingArray& obs, double cd, double sd,
                          const std::vector<double>* factor, int stride, double scale,
                          Calibration* out) {
  const int n = set.size();
  const int m = (n + stride - 1) / stride;
  Eigen::Matrix3Xd dir_gimbal(3, m), dir_local(3, m);
  Eigen::VectorXd dir_weights(m);
  int k = 0;
  for (int i = 0; i < n; i += stride) {
    if (set.observations[i].masked() || (factor != nullptr && !((*factor)[i] > 0.0))) continue;
    const PointingObservation& o = obs[i];
    double u[3], ta[3], te[3];
    DirectionAndTangents(o.cos_az, o.sin_az, o.cos_el * cd - o.sin_el * sd,
                         o.sin_el * cd + o.cos_el * sd, set.convention, u, ta, te);
    dir_gimbal.col(k) = Eigen::Map<const Eigen::Vector3d>(u);
    dir_local.col(k) = Eigen::Map<const Eigen::Vector3d>(o.target_in_local).normalized();
    dir_weights[k] = set.observations[i].weight * scale * (factor ? (*factor)[i] : 1.0);
    ++k;
  }
  AlignDirections(options, dir_gimbal.leftCols(k), dir_local.leftCols(k), dir_weights.head(k),
                  &out->local_from_gimbal, nullptr);
  out->translation_in_gimbal.setZero();
}

}  // namespace

void ClosedFormFromPointing(const ClosedFormOptions& options, const ObservationSet& set,
                            const PointingArray& obs, double d_rad,
                            const std::vector<double>* factor, int stride, double scale,
                            Calibration* out) {
  const int n = set.size();
  auto kept = [&](int i) {
    return !set.observations[i].masked() && (factor == nullptr || (*factor)[i] > 0.0);
  };
  // Whether there are 3 positions: the first 3 found will do (a count would read every
  // observation, serially).
  int num_positions = 0;
  for (int i = 0; i < n && num_positions < 3; i += stride)
    num_positions += kept(i) && !obs[i].reference_is_direction;
  const double cd = std::cos(d_rad), sd = std::sin(d_rad);
  if (num_positions < 3)
    return DirectionsClosedForm(options, set, obs, cd, sd, factor, stride, scale, out);
  // The sampled indices i = j * stride, j in [0, m), accumulated in parallel.
  const int m = (n + stride - 1) / stride;
  const ClosedFormAccumulator positions =
      AccumulateInParallel(m, options.num_threads, [&](int begin, int end, PointBatch* batch) {
        for (int j = begin; j < end; ++j) {
          const int i = j * stride;
          const PointingObservation& o = obs[i];
          if (!kept(i) || o.reference_is_direction) continue;
          double u[3], ta[3], te[3];
          DirectionAndTangents(o.cos_az, o.sin_az, o.cos_el * cd - o.sin_el * sd,
                               o.sin_el * cd + o.cos_el * sd, set.convention, u, ta, te);
          const Eigen::Map<const Eigen::Vector3d> x(o.target_in_local), um(u);
          const double w = set.observations[i].weight * scale * (factor ? (*factor)[i] : 1.0);
          batch->Add((o.has_range ? o.gimbal_range : x.norm()) * um, x, w);
        }
      });
  positions.Solve(options, &out->local_from_gimbal, &out->translation_in_gimbal, nullptr);
}

// The every stride-th observation of `set` and of `obs`, contiguous: the passes of the iteration
// below read them from cache instead of one cache line (or page) apart each.
void GatherSample(const ObservationSet& set, const PointingArray& obs, int stride,
                  ObservationSet* sample_set, std::unique_ptr<PointingArray>* sample_obs) {
  const int n = set.size();
  const int m = (n + stride - 1) / stride;
  sample_set->convention = set.convention;
  sample_set->observations.resize(m);
  for (int j = 0; j < m; ++j)
    sample_set->observations[j] = set.observations[static_cast<size_t>(j) * stride];
  *sample_obs = GatherEvery(obs, stride);
}

void RobustClosedForm(const RefineOptions& options, const ObservationSet& set,
                      const PointingArray& obs, double weight_scale, Calibration* guess) {
  const ClosedFormOptions closed_form = PaperFlowOnThreads(options).closed_form;
  // Only every stride-th observation is used, gathered once.
  const int stride = CoarseStride(static_cast<int>(obs.size()));
  ObservationSet sample_set;
  std::unique_ptr<PointingArray> sample_obs;
  GatherSample(set, obs, stride, &sample_set, &sample_obs);
  const PointingArray& sample = *sample_obs;
  std::vector<double> largest, factor(sample.size(), 0.0);
  for (int iteration = 0; iteration < 10; ++iteration) {
    const SolverState s = SolverState::FromCalibration(*guess);
    const double scale =
        std::max(RobustScale(sample, set.convention, s, options.num_threads, &largest), 1e-12);
    int kept = 0;
    for (size_t i = 0; i < sample.size(); ++i) {
      const double u = largest[i] / (4.685 * scale);
      factor[i] = u < 1.0 ? (1 - u * u) * (1 - u * u) : 0.0;
      kept += factor[i] > 0.0;
    }
    if (kept < 3) return;
    Calibration next = *guess;
    try {
      ClosedFormFromPointing(closed_form, sample_set, sample, DegToRad(guess->pitch_offset_deg),
                             &factor, 1, weight_scale, &next);
    } catch (const Error&) {
      return;  // the inliers are degenerate: keep the last guess
    }
    const double change = (next.local_from_gimbal - guess->local_from_gimbal).norm();
    *guess = next;
    if (change < 1e-10) return;
  }
}

PaperFlowOptions PaperFlowOnThreads(const RefineOptions& options) {
  PaperFlowOptions paper_flow = options.paper_flow;
  paper_flow.closed_form.num_threads = options.num_threads;
  return paper_flow;
}

Calibration ComputeInitialGuess(const RefineOptions& options, const ObservationSet& set,
                                const PointingArray& obs, double weight_scale,
                                std::string* description) {
  Calibration guess;
  if (options.initial_guess == InitialGuess::kGiven) {
    guess = *options.initial_calibration;
    guess.convention = set.convention;
    *description = "given calibration";
    return guess;
  }
  guess.convention = set.convention;
  CheckEnoughObservations(set);
  const PaperFlowOptions paper_flow = PaperFlowOnThreads(options);
  // The reweighting below uses every CoarseStride()-th observation only: its start, the first
  // closed form, comes from those same observations (at 1e6 a pass over 20,000 instead of all:
  // 15-20 ms less); the whole set when the sample is degenerate.
  const bool reweight = options.loss != LossType::kNone && options.robust_initial_guess;
  int stride = reweight ? CoarseStride(set.size()) : 1;
  auto closed_form = [&](int every) {
    ClosedFormFromPointing(paper_flow.closed_form, set, obs, 0.0, nullptr, every, weight_scale,
                           &guess);
  };
  try {
    if (stride > 1) {
      try {
        closed_form(stride);
      } catch (const Error&) {
        stride = 1;  // a degenerate sample
      }
    }
    if (stride == 1) closed_form(1);
  } catch (const Error& e) {
    RethrowForSet(set, e);
  }
  *description = set.AllHaveGimbalRange(options.num_threads)
                     ? "weighted closed form (laser ranges)"
                     : "weighted closed form (reference ranges as proxies for laser ranges)";
  if (stride > 1) *description += " of one observation in " + std::to_string(stride);
  if (reweight) {
    RobustClosedForm(options, set, obs, weight_scale, &guess);
    *description += ", iteratively reweighted (Tukey)";
  }
  if (options.initial_guess == InitialGuess::kClosedFormThenPaper) {
    PaperFlowSummary ps;
    EstimatePaperFlow(paper_flow, set, &guess, &ps);
    *description += ", then the paper's flow (" + ps.BriefReport() + ")";
  }
  return guess;
}

}  // namespace internal
}  // namespace eocal
