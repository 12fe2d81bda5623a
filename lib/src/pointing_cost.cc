#include "pointing_cost.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>

namespace eocal {
namespace internal {
namespace {

struct PointingFunctor {
  PointingFunctor(const PointingObservation& o, AzimuthConvention c) : obs(o), convention(c) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* d, T* residuals) const {
    EvaluatePointingResiduals(obs, convention, q, t, d, residuals);
    return true;
  }
  PointingObservation obs;
  AzimuthConvention convention;
};

struct PointingTermsFunctor {
  explicit PointingTermsFunctor(const PointingObservation& o) : obs(o) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* d, const T* terms, const T* range_terms,
                  T* residuals) const {
    EvaluatePointingResidualsWithTerms(obs, q, t, d, terms, range_terms, residuals);
    return true;
  }
  PointingObservation obs;
};

// The parameter blocks q, t, d, terms, range terms: their offsets in the ambient vector and sizes.
constexpr int kOffsets[5] = {0, 4, 7, 8, 12}, kSizes[5] = {4, 3, 1, 4, 2};

// The P + 1 residuals and the Jacobian rows S (P x P, row-major) of a block from its normal
// matrix N, gradient g and total cost (pointing_cost.h). Jacobi scaling first (M = D^-1 N D^-1,
// D = sqrt(diag N)), so that the eigen-decomposition does not lose the small directions when the
// parameters have very different units (e.g. a survey in millimetres): S = sqrt(L) V^T D with
// M = V L V^T, z = S^-T g.
template <int P>
void CompressNormalEquations(const double* n, const double* g, double total, double* residuals,
                             double* root) {
  Eigen::Matrix<double, P, 1> d, gv;
  for (int a = 0; a < P; ++a) {
    d[a] = n[a * P + a] > 0.0 ? std::sqrt(n[a * P + a]) : 1.0;
    gv[a] = g[a] / d[a];
  }
  Eigen::Matrix<double, P, P> scaled;
  for (int a = 0; a < P; ++a)
    for (int b = 0; b < P; ++b) scaled(a, b) = 0.5 * (n[a * P + b] + n[b * P + a]) / (d[a] * d[b]);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, P, P>> eig(scaled);
  const Eigen::Matrix<double, P, 1> lambda = eig.eigenvalues();
  const double cutoff = 1e-15 * std::max(lambda.maxCoeff(), 0.0);
  const Eigen::Matrix<double, P, 1> vg = eig.eigenvectors().transpose() * gv;
  double z_norm2 = 0.0;
  for (int k = 0; k < P; ++k) {
    const double sl = std::sqrt(lambda[k] > cutoff ? lambda[k] : 0.0);
    for (int c = 0; c < P; ++c) root[k * P + c] = sl * eig.eigenvectors()(c, k) * d[c];
    residuals[k] = sl > 0.0 ? vg[k] / sl : 0.0;
    z_norm2 += residuals[k] * residuals[k];
  }
  residuals[P] = std::sqrt(std::max(0.0, total - z_norm2));
}

// N += w J^T J and g += w J^T r over `rows` rows of P (fixed-size loops the compiler
// vectorises; the full square is cheaper than the triangle, which it does not).
template <int P>
void AddRows(const double* j, const double* r, int rows, double w, double* n, double* g) {
  for (int k = 0; k < rows; ++k) {
    const double* row = j + k * P;
    const double wr = w * r[k];
    for (int a = 0; a < P; ++a) {
      const double wa = w * row[a];
      g[a] += wr * row[a];
      for (int b = 0; b < P; ++b) n[a * P + b] += wa * row[b];
    }
  }
}

}  // namespace

ceres::CostFunction* MakePointingCost(const PointingObservation& o, AzimuthConvention c) {
  if (NumPointingResiduals(o) == 3)
    return new ceres::AutoDiffCostFunction<PointingFunctor, 3, 4, 3, 1>(new PointingFunctor(o, c));
  return new ceres::AutoDiffCostFunction<PointingFunctor, 2, 4, 3, 1>(new PointingFunctor(o, c));
}

ceres::CostFunction* MakePointingTermsCost(const PointingObservation& o) {
  if (NumPointingResiduals(o) == 3)
    return new ceres::AutoDiffCostFunction<PointingTermsFunctor, 3, 4, 3, 1, 4, 2>(
        new PointingTermsFunctor(o));
  return new ceres::AutoDiffCostFunction<PointingTermsFunctor, 2, 4, 3, 1, 4, 2>(
      new PointingTermsFunctor(o));
}

BatchedPointingCost::BatchedPointingCost(const PointingArray* obs, std::vector<int> indices,
                                         AzimuthConvention convention,
                                         const ceres::LossFunction* loss,
                                         std::shared_ptr<BatchedCache> cache, bool with_terms)
    : cache_(cache ? std::move(cache) : std::make_shared<BatchedCache>()),
      obs_(obs),
      indices_(std::move(indices)),
      convention_(convention),
      loss_(loss) {
  num_parameters_ = with_terms ? 14 : 8;
  num_blocks_ = with_terms ? 5 : 3;
  set_num_residuals(num_parameters_ + 1);
  if (with_terms) {
    *mutable_parameter_block_sizes() = {4, 3, 1, 4, 2};
  } else {
    *mutable_parameter_block_sizes() = {4, 3, 1};
  }
}

bool BatchedPointingCost::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const int np = num_parameters_;
  double key[BatchedCache::kMaxParameters];
  for (int b = 0; b < num_blocks_; ++b)
    std::copy(parameters[b], parameters[b] + kSizes[b], key + kOffsets[b]);
  if (ServeFromCache(key, residuals, jacobians)) return true;
  // The Jacobian is computed with every cost, also when only the cost is asked for: Ceres asks
  // for the cost at a trial point and, when the step is accepted (nearly always here), for the
  // Jacobian at the same point next, which the cache then serves (one pass over the
  // observations per iteration instead of two).
  double n[14 * 14] = {}, g[14] = {}, total = 0.0, root[14 * 14];
  std::fill(residuals, residuals + np + 1, 0.0);
  if (np == 8) {
    if (!Accumulate(parameters[0], parameters[1], parameters[2][0], true, n, g, &total))
      return false;
    CompressNormalEquations<8>(n, g, total, residuals, root);
  } else {
    if (!AccumulateWithTerms(parameters, n, g, &total)) return false;
    CompressNormalEquations<14>(n, g, total, residuals, root);
  }
  double* none[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};
  Store(key, residuals, root, jacobians != nullptr ? jacobians : none);
  return true;
}

bool BatchedPointingCost::ServeFromCache(const double* key, double* residuals,
                                         double** jacobians) const {
  // A point within kLinearizationStep of a cached one (e.g. the last, negligible step of a
  // converged solve, or the covariance at that point) is served by the cached linearization
  // r + J dx: exact to first order, and the second-order difference (|dx|^2 ~ 1e-26 relative)
  // is far below the rounding of a full evaluation.
  const int np = num_parameters_;
  for (int e = 0; e < 2; ++e) {
    const BatchedCache::Entry& entry = cache_->entries[(cache_->newest + e) % 2];
    if (!entry.valid) continue;
    double dx[BatchedCache::kMaxParameters], scale = 1.0, largest = 0.0;
    for (int k = 0; k < np; ++k) {
      dx[k] = key[k] - entry.key[k];
      scale = std::max(scale, std::abs(entry.key[k]));
      largest = std::max(largest, std::abs(dx[k]));
    }
    if (!(largest <= kLinearizationStep * scale)) continue;
    for (int row = 0; row <= np; ++row) {
      double r = entry.residuals[row];
      for (int b = 0; b < num_blocks_ && largest > 0.0; ++b)
        for (int c = 0; c < kSizes[b]; ++c)
          r += entry.jacobians[b][row * kSizes[b] + c] * dx[kOffsets[b] + c];
      residuals[row] = r;
    }
    for (int b = 0; jacobians != nullptr && b < num_blocks_; ++b) {
      if (jacobians[b] != nullptr)
        std::copy(entry.jacobians[b].begin(), entry.jacobians[b].end(), jacobians[b]);
    }
    return true;
  }
  return false;
}

bool BatchedPointingCost::Accumulate(const double* q, const double* t, double d, bool want_jacobian,
                                     double* n, double* g, double* total) const {
  const double cd = std::cos(d), sd = std::sin(d);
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
    *total += rho[0];
    if (!want_jacobian) continue;
    AddRows<8>(&j[0][0], r, rows, rho[1], n, g);
  }
  return true;
}

TermsParameters::TermsParameters(double const* const* parameters) {
  for (int b = 0; b < 5; ++b)
    for (int c = 0; c < kSizes[b]; ++c)
      x[kOffsets[b] + c] = ceres::Jet<double, 14>(parameters[b][c], kOffsets[b] + c);
}

int EvaluateTermsRows(const PointingObservation& o, const TermsParameters& p, double* r,
                      double* jacobian) {
  ceres::Jet<double, 14> jr[3];
  const ceres::Jet<double, 14>* x = p.x;
  EvaluatePointingResidualsWithTerms(o, x + kOffsets[0], x + kOffsets[1], x + kOffsets[2],
                                     x + kOffsets[3], x + kOffsets[4], jr);
  const int rows = NumPointingResiduals(o);
  for (int k = 0; k < rows; ++k) {
    r[k] = jr[k].a;
    for (int c = 0; c < 14; ++c) jacobian[k * 14 + c] = jr[k].v[c];
  }
  return rows;
}

bool BatchedPointingCost::AccumulateWithTerms(double const* const* parameters, double* n, double* g,
                                              double* total) const {
  // Each observation's rows by forward-mode automatic differentiation over all 14 parameters.
  const TermsParameters x(parameters);
  double r[3], j[3 * 14];
  for (int index : indices_) {
    const PointingObservation& o = (*obs_)[index];
    const int rows = EvaluateTermsRows(o, x, r, j);
    double sq = 0.0;
    for (int k = 0; k < rows; ++k) sq += r[k] * r[k];
    double rho[3] = {sq, 1.0, 0.0};
    if (loss_ != nullptr) loss_->Evaluate(sq, rho);
    if (!std::isfinite(rho[0])) return false;
    *total += rho[0];
    AddRows<14>(j, r, rows, rho[1], n, g);
  }
  return true;
}

void BatchedPointingCost::Store(const double* key, const double* residuals, const double* root,
                                double** jacobians) const {
  const int np = num_parameters_;
  cache_->newest = 1 - cache_->newest;  // the older entry is replaced
  BatchedCache::Entry& entry = cache_->entries[cache_->newest];
  for (int b = 0; b < num_blocks_; ++b) {
    entry.jacobians[b].resize((np + 1) * kSizes[b]);
    for (int row = 0; row <= np; ++row) {
      for (int c = 0; c < kSizes[b]; ++c) {
        const double v = row < np ? root[row * np + kOffsets[b] + c] : 0.0;
        entry.jacobians[b][row * kSizes[b] + c] = v;
        if (jacobians[b] != nullptr) jacobians[b][row * kSizes[b] + c] = v;
      }
    }
  }
  std::copy(residuals, residuals + np + 1, entry.residuals);
  std::copy(key, key + np, entry.key);
  entry.valid = true;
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

}  // namespace internal
}  // namespace eocal
