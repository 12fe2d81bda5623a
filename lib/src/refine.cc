// The Ceres refinement. All Ceres templates of the project live in this translation unit.
#include "eocal/refine.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>

#include "eocal/parallel.h"
#include "eocal/pointing_residual.h"
#include "large_array.h"

namespace eocal {

const char* LossTypeName(LossType loss) {
  switch (loss) {
    case LossType::kNone:
      return "none";
    case LossType::kHuber:
      return "huber";
    case LossType::kCauchy:
      return "cauchy";
    case LossType::kSoftL1:
      return "soft_l1";
    case LossType::kArctan:
      return "arctan";
    case LossType::kTukey:
      return "tukey";
  }
  return "?";
}

bool ParseLossType(const std::string& name, LossType* loss) {
  for (LossType l : {LossType::kNone, LossType::kHuber, LossType::kCauchy, LossType::kSoftL1,
                     LossType::kArctan, LossType::kTukey}) {
    if (name == LossTypeName(l)) {
      *loss = l;
      return true;
    }
  }
  return false;
}

bool FixedParameters::IsFixed(int k) const {
  if (k == kRoll || k == kPitch || k == kYaw) return rotation;
  if (k >= kTx && k <= kTz) return translation[k - kTx];
  if (k == kPitchOffset) return pitch_offset;
  return false;
}

bool FixedParameters::Parse(const std::string& list, std::string* error) {
  size_t start = 0;
  while (start <= list.size()) {
    size_t comma = list.find(',', start);
    if (comma == std::string::npos) comma = list.size();
    std::string name = list.substr(start, comma - start);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    start = comma + 1;
    if (name.empty()) continue;
    if (name == "rotation") {
      rotation = true;
    } else if (name == "translation") {
      translation[0] = translation[1] = translation[2] = true;
    } else if (name == "tx" || name == "ty" || name == "tz") {
      translation[name[1] - 'x'] = true;
    } else if (name == "pitch_offset") {
      pitch_offset = true;
    } else if (name == "RC") {
      range_constant = true;
    } else if (name == "RS") {
      range_scale = true;
    } else {
      bool term = false;
      for (int k = 0; k < kNumAxisTerms; ++k) {
        if (name == AxisTermName(k)) terms[k] = term = true;
      }
      if (!term) {
        *error = "unknown parameter '" + name +
                 "' (fixable: rotation, translation, tx, ty, tz, pitch_offset, CA, NPAE, TF, TX)";
        return false;
      }
    }
  }
  return true;
}

bool RefineOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    *error = e;
    return false;
  };
  if (!(sigma_arcsec > 0.0 && std::isfinite(sigma_arcsec))) return fail("sigma_arcsec must be > 0");
  if (!(sigma_range > 0.0 && std::isfinite(sigma_range))) return fail("sigma_range must be > 0");
  if (!std::isfinite(loss_scale_arcsec)) return fail("loss_scale_arcsec must be finite");
  if (!(outlier_threshold > 0.0)) return fail("outlier_threshold must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (observations_per_block < 1) return fail("observations_per_block must be >= 1");
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0))
    return fail("rank_tolerance must be in (0, 1)");
  if (!(max_translation_sigma > 0.0) || !(max_angle_sigma_deg > 0.0))
    return fail("max_translation_sigma and max_angle_sigma_deg must be > 0");
  const bool any_term = std::any_of(terms.begin(), terms.end(), [](bool b) { return b; });
  if (any_term && initial_guess == InitialGuess::kGiven && initial_calibration &&
      initial_calibration->convention != AzimuthConvention::kNorthClockwise)
    return fail("axis terms are defined in the north_cw convention");
  if (initial_guess == InitialGuess::kGiven && !initial_calibration)
    return fail("initial_guess is kGiven but initial_calibration is empty");
  if (initial_guess == InitialGuess::kClosedFormThenPaper && !paper_flow.IsValid(error))
    return false;
  return closed_form.IsValid(error);
}

namespace {

using Clock = std::chrono::steady_clock;
using PointingArray = internal::LargeArray<PointingObservation>;

// Cost functor of one observation; parameter blocks: q (4: w, x, y, z), t (3), d (1, rad).
struct PointingCost {
  PointingCost(const PointingObservation& o, AzimuthConvention c) : obs(o), convention(c) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* d, T* residuals) const {
    EvaluatePointingResiduals(obs, convention, q, t, d, residuals);
    return true;
  }
  PointingObservation obs;
  AzimuthConvention convention;
};

// Many observations in one residual block, analytic Jacobians. The block returns 9 residuals
// r_b = [z; e] with Jacobian J_b = [S; 0], where S^T S = N = sum_i w_i J_i^T J_i (8 x 8, ambient
// parameters q, t, d), S^T z = g = sum_i w_i J_i^T r_i, and e^2 = sum_i rho(|r_i|^2) - |z|^2.
// So 0.5 |r_b|^2 is the block's exact (robust) cost, J_b^T r_b its exact gradient and J_b^T J_b
// its exact Gauss-Newton matrix (with IRLS weights w_i = rho'(|r_i|^2) for a robust loss).
class BatchedPointingCost : public ceres::CostFunction {
 public:
  static constexpr int kResiduals = 9;
  BatchedPointingCost(const PointingArray* obs, std::vector<int> indices,
                      AzimuthConvention convention, const ceres::LossFunction* loss)
      : obs_(obs), indices_(std::move(indices)), convention_(convention), loss_(loss) {
    set_num_residuals(kResiduals);
    *mutable_parameter_block_sizes() = {4, 3, 1};
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    // The solver's last Jacobian evaluation is at the final point, where the covariance and the
    // identifiability analysis evaluate again: serve those from a cache.
    const double key[8] = {parameters[0][0], parameters[0][1], parameters[0][2], parameters[0][3],
                           parameters[1][0], parameters[1][1], parameters[1][2], parameters[2][0]};
    if (jacobians != nullptr && cache_valid_ && std::memcmp(key, cache_key_, sizeof(key)) == 0) {
      std::copy(cache_residuals_, cache_residuals_ + kResiduals, residuals);
      for (int b = 0; b < 3; ++b) {
        if (jacobians[b] != nullptr)
          std::copy(cache_jacobians_[b].begin(), cache_jacobians_[b].end(), jacobians[b]);
      }
      return true;
    }
    const double* q = parameters[0];
    const double* t = parameters[1];
    const double cd = std::cos(parameters[2][0]), sd = std::sin(parameters[2][0]);
    const bool want_jacobian = jacobians != nullptr;
    // N and g, accumulated with plain loops (fixed sizes, vectorised).
    double n[8][8] = {};
    double g[8] = {};
    double total = 0.0;
    double r[3];
    double j[3][8];
    for (int index : indices_) {
      const PointingObservation& o = (*obs_)[index];
      const int rows = EvaluatePointingResidualsAnalytic(o, convention_, q, t, cd, sd, r,
                                                         want_jacobian ? &j[0][0] : nullptr);
      double sq = 0.0;
      for (int k = 0; k < rows; ++k) sq += r[k] * r[k];
      double rho[3] = {sq, 1.0, 0.0};
      if (loss_ != nullptr) loss_->Evaluate(sq, rho);
      if (!std::isfinite(rho[0])) return false;
      total += rho[0];
      if (!want_jacobian) continue;
      const double w = rho[1];
      // Full 8 x 8 rank-one updates: fixed-size loops the compiler vectorises (cheaper than the
      // triangle, which it does not).
      for (int k = 0; k < rows; ++k) {
        const double* row = j[k];
        const double wr = w * r[k];
        for (int a = 0; a < 8; ++a) {
          const double wa = w * row[a];
          g[a] += wr * row[a];
          for (int b = 0; b < 8; ++b) n[a][b] += wa * row[b];
        }
      }
    }
    for (int k = 0; k < kResiduals; ++k) residuals[k] = 0.0;
    if (!want_jacobian) {
      residuals[0] = std::sqrt(total);
      return true;
    }
    Eigen::Matrix<double, 8, 8> full;
    Eigen::Matrix<double, 8, 1> gv;
    for (int a = 0; a < 8; ++a) {
      gv[a] = g[a];
      for (int b = 0; b < 8; ++b) full(a, b) = 0.5 * (n[a][b] + n[b][a]);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 8, 8>> eig(full);
    const Eigen::Matrix<double, 8, 1> lambda = eig.eigenvalues();
    const double cutoff = 1e-15 * std::max(lambda.maxCoeff(), 0.0);
    Eigen::Matrix<double, 8, 8> root;  // S = diag(sqrt(lambda)) V^T
    Eigen::Matrix<double, 8, 1> z;
    const Eigen::Matrix<double, 8, 1> vg = eig.eigenvectors().transpose() * gv;
    for (int k = 0; k < 8; ++k) {
      const double l = lambda[k] > cutoff ? lambda[k] : 0.0;
      const double sl = std::sqrt(l);
      root.row(k) = sl * eig.eigenvectors().col(k).transpose();
      z[k] = sl > 0.0 ? vg[k] / sl : 0.0;
    }
    for (int k = 0; k < 8; ++k) residuals[k] = z[k];
    residuals[8] = std::sqrt(std::max(0.0, total - z.squaredNorm()));
    const int offsets[3] = {0, 4, 7}, sizes[3] = {4, 3, 1};
    for (int b = 0; b < 3; ++b) {
      cache_jacobians_[b].resize(kResiduals * sizes[b]);
      for (int rrow = 0; rrow < kResiduals; ++rrow) {
        for (int c = 0; c < sizes[b]; ++c) {
          const double v = rrow < 8 ? root(rrow, offsets[b] + c) : 0.0;
          cache_jacobians_[b][rrow * sizes[b] + c] = v;
          if (jacobians[b] != nullptr) jacobians[b][rrow * sizes[b] + c] = v;
        }
      }
    }
    std::copy(residuals, residuals + kResiduals, cache_residuals_);
    std::copy(key, key + 8, cache_key_);
    cache_valid_ = true;
    return true;
  }

 private:
  // Last Jacobian evaluation (each block is evaluated by one thread at a time).
  mutable bool cache_valid_ = false;
  mutable double cache_key_[8] = {};
  mutable double cache_residuals_[kResiduals] = {};
  mutable std::vector<double> cache_jacobians_[3];
  const PointingArray* obs_;
  std::vector<int> indices_;
  AzimuthConvention convention_;
  const ceres::LossFunction* loss_;
};

// With axis terms: parameter blocks q (4), t (3), d (1), terms (4: CA, NPAE, TF, TX in rad).
struct PointingTermsCost {
  explicit PointingTermsCost(const PointingObservation& o) : obs(o) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* d, const T* terms, const T* range_terms,
                  T* residuals) const {
    EvaluatePointingResidualsWithTerms(obs, q, t, d, terms, range_terms, residuals);
    return true;
  }
  PointingObservation obs;
};

ceres::CostFunction* MakeTermsCost(const PointingObservation& o) {
  if (NumPointingResiduals(o) == 3)
    return new ceres::AutoDiffCostFunction<PointingTermsCost, 3, 4, 3, 1, 4, 2>(
        new PointingTermsCost(o));
  return new ceres::AutoDiffCostFunction<PointingTermsCost, 2, 4, 3, 1, 4, 2>(
      new PointingTermsCost(o));
}

ceres::CostFunction* MakeCost(const PointingObservation& o, AzimuthConvention c) {
  if (NumPointingResiduals(o) == 3)
    return new ceres::AutoDiffCostFunction<PointingCost, 3, 4, 3, 1>(new PointingCost(o, c));
  return new ceres::AutoDiffCostFunction<PointingCost, 2, 4, 3, 1>(new PointingCost(o, c));
}

std::unique_ptr<ceres::LossFunction> MakeLoss(LossType type, double scale) {
  switch (type) {
    case LossType::kNone:
      return nullptr;
    case LossType::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case LossType::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case LossType::kSoftL1:
      return std::make_unique<ceres::SoftLOneLoss>(scale);
    case LossType::kArctan:
      return std::make_unique<ceres::ArctanLoss>(scale);
    case LossType::kTukey:
      return std::make_unique<ceres::TukeyLoss>(scale);
  }
  return nullptr;
}

void MakePointingObservations(const RefineOptions& options, const ObservationSet& set,
                              PointingArray* out) {
  const double sigma_rad = options.sigma_arcsec / kArcsecPerRad;
  ParallelFor(set.size(), options.num_threads, [&](int begin, int end) {
    for (int i = begin; i < end; ++i)
      out->Emplace(i, MakePointingObservation(set.observations[i], sigma_rad, options.sigma_range,
                                              options.use_ranges));
  });
}

// The solver state: quaternion (w, x, y, z) of local_from_gimbal, T, d in radians.
struct State {
  double q[4] = {1, 0, 0, 0};
  double t[3] = {0, 0, 0};
  double d[1] = {0};
  double terms[kNumAxisTerms] = {0, 0, 0, 0};  // radians
  double range_terms[2] = {0, 0};              // RC (length), RS (fraction)
  bool with_terms = false;                     // evaluate with the axis-term model

  static State FromCalibration(const Calibration& c) {
    State s;
    const Eigen::Matrix3d& r = c.local_from_gimbal;
    const double rm[9] = {r(0, 0), r(1, 0), r(2, 0), r(0, 1), r(1, 1),
                          r(2, 1), r(0, 2), r(1, 2), r(2, 2)};
    ceres::RotationMatrixToQuaternion(ceres::ColumnMajorAdapter3x3(rm), s.q);
    for (int k = 0; k < 3; ++k) s.t[k] = c.translation_in_gimbal[k];
    s.d[0] = DegToRad(c.pitch_offset_deg);
    for (int k = 0; k < kNumAxisTerms; ++k) s.terms[k] = c.terms.arcsec[k] / kArcsecPerRad;
    s.range_terms[0] = c.range_terms.constant_m;
    s.range_terms[1] = c.range_terms.scale_ppm * 1e-6;
    s.with_terms = c.terms.Any() || c.range_terms.Any();
    return s;
  }
  Calibration ToCalibration(AzimuthConvention convention) const {
    Calibration c;
    double rm[9];
    ceres::QuaternionToRotation(q, ceres::ColumnMajorAdapter3x3(rm));
    c.local_from_gimbal << rm[0], rm[3], rm[6], rm[1], rm[4], rm[7], rm[2], rm[5], rm[8];
    c.local_from_gimbal = NearestRotation(c.local_from_gimbal);
    c.translation_in_gimbal = Eigen::Vector3d(t[0], t[1], t[2]);
    c.pitch_offset_deg = RadToDeg(d[0]);
    for (int k = 0; k < kNumAxisTerms; ++k) c.terms.arcsec[k] = terms[k] * kArcsecPerRad;
    c.range_terms.constant_m = range_terms[0];
    c.range_terms.scale_ppm = range_terms[1] * 1e6;
    c.convention = convention;
    return c;
  }
};

// Whitened residuals of one observation at a state (with the axis-term model when it has terms).
int EvaluateAt(const PointingObservation& o, AzimuthConvention c, const State& s, double cd,
               double sd, double* r) {
  if (s.with_terms) {
    EvaluatePointingResidualsWithTerms(o, s.q, s.t, s.d, s.terms, s.range_terms, r);
    return NumPointingResiduals(o);
  }
  return EvaluatePointingResidualsAnalytic(o, c, s.q, s.t, cd, sd, r, nullptr);
}

double Median(std::vector<float> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// Each observation's largest |whitened residual component| at `s`, and the robust scale
// 1.4826 x median |component|. The median is taken over the components of at most
// kMedianSample observations evenly spaced through the set (all of them up to that size).
constexpr int kMedianSample = 200000;
// Only observations i with i % stride == 0 are evaluated (the others get 0).
double RobustScale(const PointingArray& obs, AzimuthConvention c, const State& s, int num_threads,
                   std::vector<double>* largest, int stride = 1) {
  const int n = static_cast<int>(obs.size());
  largest->assign(n, 0.0);
  const double cd = std::cos(s.d[0]), sd = std::sin(s.d[0]);
  const int m = (n + stride - 1) / stride;
  ParallelFor(m, num_threads, [&](int begin, int end) {
    double r[3];
    for (int k = begin; k < end; ++k) {
      const int i = k * stride;
      const int rows = EvaluateAt(obs[i], c, s, cd, sd, r);
      double big = 0.0;
      for (int j = 0; j < rows; ++j) big = std::max(big, std::abs(r[j]));
      (*largest)[i] = big;
    }
  });
  const int sample_stride = stride * std::max(1, m / kMedianSample);
  std::vector<float> sample;
  sample.reserve(3 * (n / sample_stride + 1));
  double r[3];
  for (int i = 0; i < n; i += sample_stride) {
    const int rows = EvaluateAt(obs[i], c, s, cd, sd, r);
    for (int k = 0; k < rows; ++k) sample.push_back(static_cast<float>(std::abs(r[k])));
  }
  return 1.4826 * Median(std::move(sample));
}

// Large surveys: the robust initial guess and the Huber pre-solve use every stride-th
// observation, at most about this many.
constexpr int kCoarseSample = 20000;
int CoarseStride(int n) { return std::max(1, n / kCoarseSample); }

// The closed form (closed_form.h) straight from the precomputed trigonometry (pitch offset
// d_rad), streaming: observation i is used with weight w_i * factor[i] when factor[i] > 0 (all when
// factor is null). Like EstimateClosedForm(): positions when at least 3 references are positions
// (gimbal points at the laser range, or at the reference range as a proxy), else directions.
void ClosedFormFromPointing(const ClosedFormOptions& options, const ObservationSet& set,
                            const PointingArray& obs, AzimuthConvention convention, double d_rad,
                            const std::vector<double>* factor, Calibration* out) {
  const int n = set.size();
  auto kept = [&](int i) { return factor == nullptr || (*factor)[i] > 0.0; };
  int num_positions = 0;
  for (int i = 0; i < n; ++i) num_positions += kept(i) && !obs[i].reference_is_direction;
  const bool positions = num_positions >= 3;
  const double cd = std::cos(d_rad), sd = std::sin(d_rad);
  ClosedFormAccumulator accumulator;
  Eigen::Matrix3Xd dir_gimbal, dir_local;
  Eigen::VectorXd dir_weights;
  if (!positions) {
    dir_gimbal.resize(3, n);
    dir_local.resize(3, n);
    dir_weights.resize(n);
  }
  int k = 0;
  for (int i = 0; i < n; ++i) {
    const PointingObservation& o = obs[i];
    if (!kept(i) || (positions && o.reference_is_direction)) continue;
    double u[3], ta[3], te[3];
    DirectionAndTangents(o.cos_az, o.sin_az, o.cos_el * cd - o.sin_el * sd,
                         o.sin_el * cd + o.cos_el * sd, convention, u, ta, te);
    const Eigen::Map<const Eigen::Vector3d> x(o.target_in_local), um(u);
    const double w = set.observations[i].weight * (factor ? (*factor)[i] : 1.0);
    if (positions) {
      accumulator.Add((o.has_range ? o.gimbal_range : x.norm()) * um, x, w);
    } else {
      dir_gimbal.col(k) = um;
      dir_local.col(k) = x.normalized();
      dir_weights[k] = w;
      ++k;
    }
  }
  if (positions) {
    accumulator.Solve(options, &out->local_from_gimbal, &out->translation_in_gimbal, nullptr);
  } else {
    AlignDirections(options, dir_gimbal.leftCols(k), dir_local.leftCols(k), dir_weights.head(k),
                    &out->local_from_gimbal, nullptr);
    out->translation_in_gimbal.setZero();
  }
}

// Iteratively reweighted closed form (Tukey weights), for a guess that gross outliers do not spoil.
void RobustClosedForm(const RefineOptions& options, const ObservationSet& set,
                      const PointingArray& obs, Calibration* guess) {
  std::vector<double> largest, factor(obs.size());
  const int stride = CoarseStride(static_cast<int>(obs.size()));
  for (int iteration = 0; iteration < 10; ++iteration) {
    const State s = State::FromCalibration(*guess);
    const double scale =
        std::max(RobustScale(obs, set.convention, s, options.num_threads, &largest, stride), 1e-12);
    int kept = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      if (i % stride != 0) {
        factor[i] = 0.0;
        continue;
      }
      const double u = largest[i] / (4.685 * scale);
      factor[i] = u < 1.0 ? (1 - u * u) * (1 - u * u) : 0.0;
      kept += factor[i] > 0.0;
    }
    if (kept < 3) return;
    Calibration next = *guess;
    try {
      ClosedFormFromPointing(options.closed_form, set, obs, set.convention,
                             DegToRad(guess->pitch_offset_deg), &factor, &next);
    } catch (const Error&) {
      return;  // the inliers are degenerate: keep the last guess
    }
    const double change = (next.local_from_gimbal - guess->local_from_gimbal).norm();
    *guess = next;
    if (change < 1e-10) return;
  }
}

class ProblemBuilder {
 public:
  ProblemBuilder(const RefineOptions& options, const PointingArray& obs,
                 AzimuthConvention convention, bool fix_translation_all)
      : options_(options),
        obs_(obs),
        convention_(convention),
        fix_translation_all_(fix_translation_all) {}

  // Builds the problem over observations with use[i] true, with `loss` (may be null).
  std::unique_ptr<ceres::Problem> Build(State* state, const std::vector<bool>& use,
                                        ceres::LossFunction* loss) {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    auto problem = std::make_unique<ceres::Problem>(po);
    problem->AddParameterBlock(state->q, 4, new ceres::QuaternionManifold());
    problem->AddParameterBlock(state->t, 3);
    problem->AddParameterBlock(state->d, 1);
    if (state->with_terms) {
      problem->AddParameterBlock(state->terms, kNumAxisTerms);
      std::vector<int> held;
      for (int k = 0; k < kNumAxisTerms; ++k)
        if (!options_.terms[k] || options_.fixed.terms[k]) held.push_back(k);
      if (held.size() == kNumAxisTerms) {
        problem->SetParameterBlockConstant(state->terms);
      } else if (!held.empty()) {
        problem->SetManifold(state->terms, new ceres::SubsetManifold(kNumAxisTerms, held));
      }
      problem->AddParameterBlock(state->range_terms, 2);
      const bool rc = options_.range_constant && !options_.fixed.range_constant;
      const bool rs = options_.range_scale && !options_.fixed.range_scale;
      if (!rc && !rs) {
        problem->SetParameterBlockConstant(state->range_terms);
      } else if (!rc || !rs) {
        problem->SetManifold(state->range_terms, new ceres::SubsetManifold(2, {rc ? 1 : 0}));
      }
      for (size_t i = 0; i < obs_.size(); ++i) {
        if (!use[i]) continue;
        problem->AddResidualBlock(MakeTermsCost(obs_[i]), loss, state->q, state->t, state->d,
                                  state->terms, state->range_terms);
      }
    } else if (options_.evaluation == RefineOptions::Evaluation::kAutoDiffPerObservation) {
      for (size_t i = 0; i < obs_.size(); ++i) {
        if (!use[i]) continue;
        problem->AddResidualBlock(MakeCost(obs_[i], convention_), loss, state->q, state->t,
                                  state->d);
      }
    } else {
      std::vector<int> indices;
      const size_t per_block = static_cast<size_t>(options_.observations_per_block);
      for (size_t i = 0; i < obs_.size(); ++i) {
        if (!use[i]) continue;
        indices.push_back(static_cast<int>(i));
        if (indices.size() == per_block) {
          problem->AddResidualBlock(
              new BatchedPointingCost(&obs_, std::move(indices), convention_, loss), nullptr,
              state->q, state->t, state->d);
          indices.clear();
        }
      }
      if (!indices.empty())
        problem->AddResidualBlock(
            new BatchedPointingCost(&obs_, std::move(indices), convention_, loss), nullptr,
            state->q, state->t, state->d);
    }
    if (options_.fixed.rotation) problem->SetParameterBlockConstant(state->q);
    if (options_.fixed.pitch_offset) problem->SetParameterBlockConstant(state->d);
    std::vector<int> fixed_t;
    for (int k = 0; k < 3; ++k)
      if (options_.fixed.translation[k] || fix_translation_all_) fixed_t.push_back(k);
    if (fixed_t.size() == 3) {
      problem->SetParameterBlockConstant(state->t);
    } else if (!fixed_t.empty()) {
      problem->SetManifold(state->t, new ceres::SubsetManifold(3, fixed_t));
    }
    return problem;
  }

  ceres::Solver::Summary Solve(ceres::Problem* problem) const {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = options_.max_iterations;
    so.function_tolerance = options_.function_tolerance;
    so.parameter_tolerance = options_.parameter_tolerance;
    so.gradient_tolerance = 1e-16;
    // The problem is small in parameters and well scaled: start with nearly Gauss-Newton steps.
    so.initial_trust_region_radius = 1e8;
    so.num_threads = options_.num_threads;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem, &summary);
    VLOG(2) << summary.FullReport();
    return summary;
  }

 private:
  const RefineOptions& options_;
  const PointingArray& obs_;
  AzimuthConvention convention_;
  bool fix_translation_all_;
};

// Names of the tangent-space coordinates.
struct Tangent {
  std::vector<std::string> names;
  std::vector<int> block;  // 0 rotation, 1 translation, 2 pitch offset
  std::vector<int> index;  // index within the block (rotation axis, translation component)
};

}  // namespace

bool RefineSummary::IsSolutionUsable() const {
  return converged && IsFullyDetermined() && weakly_determined.empty();
}

std::string RefineSummary::BriefReport() const {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "ceres refinement: %s, %d observations (%d outliers), cost %.6g -> %.6g, "
                "%d iterations, %.3f s, rank %d/%d%s",
                converged ? "converged" : "NOT converged", num_observations, num_outliers,
                initial_cost, final_cost, num_iterations, seconds, rank, num_free_parameters,
                IsFullyDetermined() ? "" : " (NOT all parameters determined)");
  return buf;
}

std::string RefineSummary::FullReport() const {
  std::ostringstream s;
  s << BriefReport() << "\n";
  s << "  initial guess: " << initial_guess << "\n";
  s << "  termination: " << termination << "\n";
  s << "  residuals: " << num_residuals << ", redundancy " << redundancy
    << ", a posteriori variance factor " << variance_factor << " (sigma0 "
    << std::sqrt(variance_factor) << ")\n";
  s << "  robust scale of the whitened residuals: " << robust_scale << "\n";
  if (undetermined.empty()) {
    s << "  identifiability: all " << num_free_parameters << " free parameters are determined\n";
  } else {
    s << "  identifiability: the data determine " << rank << " of " << num_free_parameters
      << " free parameter combinations; undetermined:\n";
    for (const std::string& u : undetermined) s << "    " << u << "\n";
  }
  for (const std::string& w : weakly_determined) s << "  not determined in practice: " << w << "\n";
  for (const std::string& t : term_reports) s << "  term " << t << "\n";
  if (std::isfinite(population_sd_arcsec))
    s << "  population SD (sky residuals, dof-corrected): " << population_sd_arcsec << " arcsec\n";
  for (const std::string& w : warnings) s << "  warning: " << w << "\n";
  s << "  time:";
  for (const auto& [name, sec] : phase_seconds) s << " " << name << " " << sec << " s;";
  s << "\n";
  return s.str();
}

void Refine(const RefineOptions& options, const ObservationSet& input, RefineResult* result,
            RefineSummary* summary) {
  const auto start = Clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid refinement options: " + error);
  ValidateObservations(input);
  // Angles only: the laser ranges are not used anywhere (guess, fit, residuals).
  ObservationSet angles_only;
  if (!options.use_ranges && input.AnyHasGimbalRange()) {
    angles_only = input;
    for (Observation& o : angles_only.observations) o.gimbal_range = std::nan("");
  }
  const ObservationSet& set = angles_only.observations.empty() ? input : angles_only;
  RefineSummary local_summary;
  RefineSummary* sum = summary ? summary : &local_summary;
  *sum = RefineSummary();
  *result = RefineResult();
  sum->num_observations = set.size();
  const AzimuthConvention conv = set.convention;
  PointingArray obs(set.observations.size());
  MakePointingObservations(options, set, &obs);
  const bool robust = options.loss != LossType::kNone;
  auto phase_start = start;
  auto phase = [&](const char* name) {
    const auto now = Clock::now();
    sum->phase_seconds.emplace_back(name, std::chrono::duration<double>(now - phase_start).count());
    phase_start = now;
  };
  phase("validation and setup");

  // Initial guess.
  Calibration guess;
  if (options.initial_guess == InitialGuess::kGiven) {
    guess = *options.initial_calibration;
    guess.convention = conv;
    sum->initial_guess = "given calibration";
  } else {
    guess.convention = conv;
    ClosedFormFromPointing(options.closed_form, set, obs, conv, 0.0, nullptr, &guess);
    sum->initial_guess =
        set.AllHaveGimbalRange()
            ? "weighted closed form (laser ranges)"
            : "weighted closed form (reference ranges as proxies for laser ranges)";
    if (robust && options.robust_initial_guess) {
      RobustClosedForm(options, set, obs, &guess);
      sum->initial_guess += ", iteratively reweighted (Tukey)";
    }
    if (options.initial_guess == InitialGuess::kClosedFormThenPaper) {
      PaperFlowOptions po = options.paper_flow;
      po.closed_form = options.closed_form;
      PaperFlowSummary ps;
      EstimatePaperFlow(po, set, &guess, &ps);
      sum->initial_guess += ", then the paper's flow (" + ps.BriefReport() + ")";
    }
  }
  sum->initial_calibration = guess;
  phase("initial guess");

  // Every reference a direction: the translation has no effect; hold it at its initial value.
  const bool directions_only = set.AllReferencesAreDirections();
  if (directions_only)
    sum->warnings.push_back(
        "every reference is a direction: the translation has no effect and is held fixed");

  const bool any_term =
      std::any_of(options.terms.begin(), options.terms.end(), [](bool b) { return b; });
  if (any_term && conv != AzimuthConvention::kNorthClockwise)
    throw Error("axis terms (CA, NPAE, TF, TX) are defined in the north_cw azimuth convention",
                "give the observations with --azimuth=north_cw");
  State state = State::FromCalibration(guess);
  const bool any_range_term = options.range_constant || options.range_scale;
  if (any_range_term && !set.AnyHasGimbalRange())
    throw Error("the range terms RC and RS need laser ranges (gimbal_range_m)", "drop RC and RS");
  state.with_terms = state.with_terms || any_term || any_range_term;
  ProblemBuilder builder(options, obs, conv, directions_only);
  std::vector<bool> use(obs.size(), true);

  const double scale =
      (options.loss_scale_arcsec > 0.0 ? options.loss_scale_arcsec : 3.0 * options.sigma_arcsec) /
      options.sigma_arcsec;
  std::unique_ptr<ceres::LossFunction> loss = MakeLoss(options.loss, scale);
  std::unique_ptr<ceres::LossFunction> huber = MakeLoss(LossType::kHuber, scale);
  bool first = true;
  auto run = [&](ceres::LossFunction* l, const std::vector<bool>& subset) {
    std::unique_ptr<ceres::Problem> problem = builder.Build(&state, subset, l);
    const ceres::Solver::Summary s = builder.Solve(problem.get());
    if (first) sum->initial_cost = s.initial_cost;
    first = false;
    sum->final_cost = s.final_cost;
    sum->num_iterations += static_cast<int>(s.iterations.size());
    for (const ceres::IterationSummary& it : s.iterations) sum->iteration_costs.push_back(it.cost);
    sum->termination =
        ceres::TerminationTypeToString(s.termination_type) + std::string(": ") + s.message;
    sum->converged = s.termination_type == ceres::CONVERGENCE;
  };
  // Redescending losses start from a Huber solution, which has a single basin. On large surveys
  // (coarse-to-fine, when the outliers are refitted without) the robust solves run on every
  // CoarseStride()-th observation: they only have to separate the outliers, and the final
  // estimate is the least-squares refit of all inliers.
  const bool refit_mode = robust && options.refit_without_outliers;
  const int stride = CoarseStride(set.size());
  std::vector<bool> coarse(obs.size(), false);
  for (size_t i = 0; i < obs.size(); i += stride) coarse[i] = true;
  if (options.loss == LossType::kCauchy || options.loss == LossType::kArctan ||
      options.loss == LossType::kTukey) {
    run(huber.get(), coarse);
  }
  run(loss.get(), (refit_mode && stride > 1) ? coarse : use);
  phase("solve");

  // Outliers: classify, refit on the inliers, and classify again until the set is stable.
  std::vector<double> largest;
  auto classify = [&]() {
    sum->robust_scale = RobustScale(obs, conv, state, options.num_threads, &largest);
    const double classify_scale = std::max(sum->robust_scale, 1.0);
    result->normalized_residual.resize(obs.size());
    int changed = 0;
    sum->num_outliers = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      result->normalized_residual[i] = largest[i] / classify_scale;
      const bool inlier = result->normalized_residual[i] <= options.outlier_threshold;
      changed += inlier != use[i];
      use[i] = inlier;
      sum->num_outliers += !inlier;
    }
    return changed;
  };
  int changed = classify();
  phase("outlier classification");
  std::unique_ptr<ceres::Problem> final_problem;
  if (refit_mode && (sum->num_outliers > 0 || stride > 1)) {
    for (int round = 0; round < 3; ++round) {
      final_problem = builder.Build(&state, use, nullptr);
      const ceres::Solver::Summary s = builder.Solve(final_problem.get());
      sum->final_cost = s.final_cost;
      sum->num_iterations += static_cast<int>(s.iterations.size());
      for (const ceres::IterationSummary& it : s.iterations)
        sum->iteration_costs.push_back(it.cost);
      sum->termination =
          ceres::TerminationTypeToString(s.termination_type) + std::string(": ") + s.message;
      sum->converged = s.termination_type == ceres::CONVERGENCE;
      if (changed == 0 && round > 0) break;
      const std::vector<bool> before = use;
      changed = classify();
      if (changed == 0) break;
      if (round == 2) {
        use = before;  // keep the set the final solve used
        sum->warnings.push_back("the outlier set was still changing after 3 refits");
      }
    }
    // The reported flags are those of the set the final solve used.
    sum->num_outliers = 0;
    for (size_t i = 0; i < obs.size(); ++i) sum->num_outliers += !use[i];
  } else {
    // Outliers (if any) are reported but kept in the fit.
    const int flagged = sum->num_outliers;
    std::fill(use.begin(), use.end(), true);
    final_problem = builder.Build(&state, use, loss.get());
    if (!robust && flagged > 0) {
      sum->warnings.push_back(std::to_string(flagged) +
                              " observation(s) look like outliers but the loss is 'none': they "
                              "were kept; use --loss=cauchy (or another robust loss)");
    }
  }
  result->calibration = state.ToCalibration(conv);
  phase("refit");

  // Identifiability and covariance.
  std::vector<double*> blocks;
  Tangent tangent;
  if (!final_problem->IsParameterBlockConstant(state.q)) {
    blocks.push_back(state.q);
    const char* axes[3] = {"rotation about local x (East)", "rotation about local y (North)",
                           "rotation about local z (Up)"};
    for (int k = 0; k < 3; ++k) {
      tangent.names.push_back(axes[k]);
      tangent.block.push_back(0);
      tangent.index.push_back(k);
    }
  }
  if (!final_problem->IsParameterBlockConstant(state.t)) {
    blocks.push_back(state.t);
    for (int k = 0; k < 3; ++k) {
      if (options.fixed.translation[k]) continue;
      tangent.names.push_back(ParameterName(kTx + k));
      tangent.block.push_back(1);
      tangent.index.push_back(k);
    }
  }
  if (!final_problem->IsParameterBlockConstant(state.d)) {
    blocks.push_back(state.d);
    tangent.names.push_back("pitch_offset");
    tangent.block.push_back(2);
    tangent.index.push_back(0);
  }
  if (state.with_terms && !final_problem->IsParameterBlockConstant(state.range_terms)) {
    blocks.push_back(state.range_terms);
    const bool rc = options.range_constant && !options.fixed.range_constant;
    const bool rs = options.range_scale && !options.fixed.range_scale;
    if (rc) {
      tangent.names.push_back("RC");
      tangent.block.push_back(4);
      tangent.index.push_back(0);
    }
    if (rs) {
      tangent.names.push_back("RS");
      tangent.block.push_back(4);
      tangent.index.push_back(1);
    }
  }
  if (state.with_terms && !final_problem->IsParameterBlockConstant(state.terms)) {
    blocks.push_back(state.terms);
    for (int k = 0; k < kNumAxisTerms; ++k) {
      if (!options.terms[k] || options.fixed.terms[k]) continue;
      tangent.names.push_back(AxisTermName(k));
      tangent.block.push_back(3);
      tangent.index.push_back(k);
    }
  }
  const int nt = static_cast<int>(tangent.names.size());
  sum->num_free_parameters = nt;

  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.num_threads = options.num_threads;
  double cost = 0.0;
  std::vector<double> residual_vector;
  ceres::CRSMatrix jac;
  final_problem->Evaluate(eo, &cost, &residual_vector, nullptr, nt > 0 ? &jac : nullptr);
  sum->num_residuals = 0;
  for (size_t i = 0; i < obs.size(); ++i)
    if (use[i]) sum->num_residuals += NumPointingResiduals(obs[i]);
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nt, nt);
  for (int row = 0; row < jac.num_rows; ++row) {
    for (int a = jac.rows[row]; a < jac.rows[row + 1]; ++a) {
      for (int b = jac.rows[row]; b < jac.rows[row + 1]; ++b) {
        normal(jac.cols[a], jac.cols[b]) += jac.values[a] * jac.values[b];
      }
    }
  }
  // Column scaling, then the eigen-decomposition: eigenvalues of the scaled normal matrix are the
  // squared singular values of the column-scaled Jacobian.
  Eigen::VectorXd col_scale(nt);
  for (int k = 0; k < nt; ++k) col_scale[k] = std::sqrt(normal(k, k));
  const double max_scale = nt > 0 ? col_scale.maxCoeff() : 0.0;
  // A column with (numerically) no effect on the residuals is left unscaled: it is all zeros.
  std::vector<bool> zero_column(nt, false);
  for (int k = 0; k < nt; ++k) {
    zero_column[k] = !(col_scale[k] > 1e-14 * max_scale);
    if (zero_column[k]) col_scale[k] = 1.0;
  }
  Eigen::MatrixXd scaled = normal;
  for (int a = 0; a < nt; ++a) {
    for (int b = 0; b < nt; ++b) {
      scaled(a, b) =
          (zero_column[a] || zero_column[b]) ? 0.0 : normal(a, b) / (col_scale[a] * col_scale[b]);
    }
  }
  std::vector<Eigen::VectorXd> null_vectors;  // in unscaled tangent coordinates
  std::vector<Eigen::VectorXd> null_scaled;
  int rank = 0;
  if (nt > 0) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    const Eigen::VectorXd ev = eig.eigenvalues();  // ascending
    const double emax = std::max(ev.maxCoeff(), 1e-300);
    for (int k = 0; k < nt; ++k) {
      const double rel_sv = std::sqrt(std::max(ev[k], 0.0) / emax);
      if (rel_sv < options.rank_tolerance) {
        Eigen::VectorXd ns = eig.eigenvectors().col(k);
        Eigen::VectorXd n = ns.cwiseQuotient(col_scale);
        null_vectors.push_back(n.normalized());
        null_scaled.push_back(ns);
      } else {
        ++rank;
        if (rel_sv < 1e-4) {
          char buf[200];
          std::snprintf(buf, sizeof(buf),
                        "a parameter combination is only weakly determined (relative singular "
                        "value %.2e): expect large sigmas and correlations",
                        rel_sv);
          sum->warnings.push_back(buf);
        }
      }
    }
  }
  sum->rank = rank;
  for (const Eigen::VectorXd& ns : null_scaled) {
    std::string d = "";
    for (int a = 0; a < nt; ++a) {
      if (std::abs(ns[a]) < 0.05) continue;
      char buf[128];
      std::snprintf(buf, sizeof(buf), "%s%+.2f %s", d.empty() ? "" : " ", ns[a],
                    tangent.names[a].c_str());
      d += buf;
    }
    sum->undetermined.push_back("combination " + d);
  }
  if (!null_scaled.empty()) {
    sum->warnings.push_back("the data do not determine every parameter (" +
                            std::to_string(sum->num_residuals) + " residuals, rank " +
                            std::to_string(rank) + " of " + std::to_string(nt) +
                            "): add targets, laser ranges, or a spread in range and elevation, or "
                            "fix parameters with --fix");
  }
  sum->redundancy = sum->num_residuals - rank;
  if (sum->redundancy > 0) {
    sum->variance_factor = 2.0 * cost / sum->redundancy;
  } else {
    sum->variance_factor = 1.0;
    sum->warnings.push_back(
        "no redundancy (as many residuals as determined parameters): the "
        "covariance is the a priori one, from the given sigmas");
  }

  // The map from the tangent space to the 7 reported parameters (deg, length, deg).
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(kNumParameters, nt);
  {
    ceres::QuaternionManifold manifold;
    for (int a = 0; a < nt; ++a) {
      if (tangent.block[a] == 0) {
        const double h = 1e-7;
        double delta[3] = {0, 0, 0};
        double qp[4], qm[4];
        delta[tangent.index[a]] = h;
        manifold.Plus(state.q, delta, qp);
        delta[tangent.index[a]] = -h;
        manifold.Plus(state.q, delta, qm);
        State sp = state, sm = state;
        std::copy(qp, qp + 4, sp.q);
        std::copy(qm, qm + 4, sm.q);
        const EulerXyzDeg ep = sp.ToCalibration(conv).Euler();
        const EulerXyzDeg em = sm.ToCalibration(conv).Euler();
        g(kRoll, a) = WrapDeg180(ep.roll_deg - em.roll_deg) / (2 * h);
        g(kPitch, a) = WrapDeg180(ep.pitch_deg - em.pitch_deg) / (2 * h);
        g(kYaw, a) = WrapDeg180(ep.yaw_deg - em.yaw_deg) / (2 * h);
      } else if (tangent.block[a] == 1) {
        g(kTx + tangent.index[a], a) = 1.0;
      } else if (tangent.block[a] == 2) {
        g(kPitchOffset, a) = kDegPerRad;
      }  // axis terms (block 3) are reported separately below
    }
  }

  // Covariance in the tangent space: ceres::Covariance (DENSE_SVD) drops the null space.
  Eigen::MatrixXd cov_tangent = Eigen::MatrixXd::Constant(nt, nt, std::nan(""));
  bool have_cov = false;
  if (options.compute_covariance && nt > 0) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = nt - rank;
    co.min_reciprocal_condition_number = 1e-300;
    co.num_threads = options.num_threads;
    ceres::Covariance covariance(co);
    std::vector<const double*> cblocks(blocks.begin(), blocks.end());
    if (covariance.Compute(cblocks, final_problem.get())) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(nt, nt);
      if (covariance.GetCovarianceMatrixInTangentSpace(cblocks, m.data())) {
        cov_tangent = m;
        have_cov = true;
      }
    }
    if (!have_cov) sum->warnings.push_back("ceres::Covariance failed: no covariance reported");
  }
  phase("identifiability and covariance");
  const Eigen::MatrixXd cov_params = g * cov_tangent * g.transpose() * sum->variance_factor;
  result->covariance.setConstant(std::nan(""));
  result->correlation.setConstant(std::nan(""));
  std::array<bool, kNumParameters> determined;
  for (int k = 0; k < kNumParameters; ++k) {
    determined[k] = false;
    bool fixed = options.fixed.IsFixed(k) || (directions_only && k >= kTx && k <= kTz);
    if (fixed) {
      result->sigma_reason[k] = directions_only && k >= kTx && k <= kTz && !options.fixed.IsFixed(k)
                                    ? "not determined: every reference is a direction (target at "
                                      "infinity), on which the translation has no effect"
                                    : "held fixed";
      continue;
    }
    const Eigen::VectorXd row = g.row(k).transpose();
    bool estimable = row.norm() > 0.0;
    for (const Eigen::VectorXd& n : null_vectors) {
      if (std::abs(row.dot(n)) > 1e-6 * row.norm()) estimable = false;
    }
    if (!estimable) {
      result->sigma_reason[k] =
          "not determined by the data: it is part of an undetermined "
          "combination (see identifiability)";
      continue;
    }
    if (!have_cov) {
      result->sigma_reason[k] = "no covariance";
      continue;
    }
    const double sigma = std::sqrt(std::max(cov_params(k, k), 0.0));
    const bool is_translation = k >= kTx && k <= kTz;
    const double bound =
        is_translation ? options.max_translation_sigma : options.max_angle_sigma_deg;
    if (sigma > bound) {
      char buf[320];
      std::snprintf(buf, sizeof(buf),
                    "not determined: its one-sigma %.3g %s exceeds the bound %.3g%s", sigma,
                    is_translation ? "(length unit)" : "deg", bound,
                    is_translation ? "; the targets are too far (or too few) for the sensor offset "
                                     "to show in the angles, and no laser range pins it down"
                                   : "; the data barely constrain it");
      result->sigma_reason[k] = buf;
      sum->weakly_determined.push_back(std::string(ParameterName(k)) + ": " + buf);
      continue;
    }
    determined[k] = true;
    result->sigma[k] = sigma;
  }
  // The one-sigma of tangent coordinate `index` of parameter block `block` (3: axis terms, 4: range
  // terms) in the reporting unit (`unit` per solver unit), or why there is none.
  auto TermSigma = [&](int block, int index, double unit, std::optional<double>* sigma,
                       std::string* reason) {
    int a = -1;
    for (int j = 0; j < nt; ++j)
      if (tangent.block[j] == block && tangent.index[j] == index) a = j;
    bool estimable = a >= 0;
    for (const Eigen::VectorXd& n : null_vectors)
      if (a >= 0 && std::abs(n[a]) > 1e-6) estimable = false;
    if (!estimable) {
      *reason =
          "not determined by the data: it is part of an undetermined combination (see "
          "identifiability)";
      return false;
    }
    if (!have_cov) {
      *reason = "no covariance";
      return false;
    }
    *sigma = std::sqrt(std::max(0.0, cov_tangent(a, a) * sum->variance_factor)) * unit;
    return true;
  };
  // Axis terms: one sigma in arcsec, or why none.
  for (int k = 0; k < kNumAxisTerms; ++k) {
    if (!options.terms[k]) {
      result->term_sigma_reason[k] = "not fitted";
      continue;
    }
    if (options.fixed.terms[k]) {
      result->term_sigma_reason[k] = "held fixed";
      continue;
    }
    if (!TermSigma(3, k, kArcsecPerRad, &result->term_sigma_arcsec[k],
                   &result->term_sigma_reason[k]))
      continue;
    // TPOINT-style significance: value / sigma.
    const double value = state.terms[k] * kArcsecPerRad;
    const double tstat =
        *result->term_sigma_arcsec[k] > 0 ? value / *result->term_sigma_arcsec[k] : 0.0;
    char buf[200];
    std::snprintf(buf, sizeof(buf), "%s = %.4f +- %.4f arcsec (t = %.1f)", AxisTermName(k), value,
                  *result->term_sigma_arcsec[k], tstat);
    sum->term_reports.push_back(buf);
    if (std::abs(tstat) < 2.0) {
      std::snprintf(
          buf, sizeof(buf),
          "%s is not significant (t = %.1f): the data barely determine it; consider leaving it out",
          AxisTermName(k), tstat);
      sum->warnings.push_back(buf);
    }
  }
  // Range terms: RC in the length unit, RS in ppm.
  for (int k = 0; k < 2; ++k) {
    const bool fitted = k == 0 ? options.range_constant : options.range_scale;
    const bool held = k == 0 ? options.fixed.range_constant : options.fixed.range_scale;
    if (!fitted || held) {
      result->range_term_sigma_reason[k] = fitted ? "held fixed" : "not fitted";
      continue;
    }
    TermSigma(4, k, k == 0 ? 1.0 : 1e6, &result->range_term_sigma[k],
              &result->range_term_sigma_reason[k]);
  }
  // Correlations above 0.9 between an axis term and any other fitted quantity (tangent space).
  if (have_cov) {
    for (int a = 0; a < nt; ++a) {
      for (int b = a + 1; b < nt; ++b) {
        if (tangent.block[a] < 3 && tangent.block[b] < 3) continue;
        const double den = std::sqrt(cov_tangent(a, a) * cov_tangent(b, b));
        const double corr = den > 0 ? cov_tangent(a, b) / den : 0.0;
        if (std::abs(corr) > 0.9) {
          char buf[200];
          std::snprintf(buf, sizeof(buf),
                        "%s and %s are strongly correlated (%.3f): hard to separate (observe both "
                        "faces, or a wider elevation range)",
                        tangent.names[a].c_str(), tangent.names[b].c_str(), corr);
          sum->warnings.push_back(buf);
        }
      }
    }
  }
  for (int a = 0; a < kNumParameters; ++a) {
    for (int b = 0; b < kNumParameters; ++b) {
      if (!determined[a] || !determined[b]) continue;
      result->covariance(a, b) = cov_params(a, b);
      const double den = *result->sigma[a] * *result->sigma[b];
      result->correlation(a, b) = den > 0 ? cov_params(a, b) / den : (a == b ? 1.0 : 0.0);
    }
  }
  for (int a = 0; a < kNumParameters; ++a) {
    for (int b = a + 1; b < kNumParameters; ++b) {
      if (determined[a] && determined[b] && std::abs(result->correlation(a, b)) > 0.9) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "%s and %s are strongly correlated (%.3f)",
                      ParameterName(a), ParameterName(b), result->correlation(a, b));
        sum->warnings.push_back(buf);
      }
    }
  }

  // Residuals in the local frame, with the outlier flags.
  std::vector<bool> is_outlier(obs.size());
  for (size_t i = 0; i < obs.size(); ++i)
    is_outlier[i] =
        refit_mode ? !use[i] : result->normalized_residual[i] > options.outlier_threshold;
  // The statistics cover the observations the final fit used: without the refit, all of them
  // (outliers are then only flagged).
  const std::vector<bool> not_in_fit =
      refit_mode ? is_outlier : std::vector<bool>(obs.size(), false);
  if (options.compute_residuals) {
    result->residuals = ComputeResiduals(result->calibration, set, &result->statistics,
                                         options.num_threads, &not_in_fit);
    for (size_t i = 0; i < obs.size(); ++i) result->residuals[i].outlier = is_outlier[i];
  } else {
    result->statistics =
        ComputeResidualStatistics(result->calibration, set, &not_in_fit, options.num_threads);
  }
  // TPOINT's population SD: the sky residuals corrected for the number of determined parameters.
  {
    int n_fit = 0;
    for (size_t i = 0; i < obs.size(); ++i) n_fit += !not_in_fit[i];
    sum->population_sd_arcsec = n_fit > rank
                                    ? result->statistics.sky_rms_arcsec *
                                          std::sqrt(static_cast<double>(n_fit) / (n_fit - rank))
                                    : std::nan("");
  }
  phase("residuals");
  sum->seconds = std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace eocal
