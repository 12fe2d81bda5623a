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

constexpr int kOffsets[3] = {0, 4, 7}, kSizes[3] = {4, 3, 1};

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
                                         std::shared_ptr<BatchedCache> cache)
    : cache_(cache ? std::move(cache) : std::make_shared<BatchedCache>()),
      obs_(obs),
      indices_(std::move(indices)),
      convention_(convention),
      loss_(loss) {
  set_num_residuals(kResiduals);
  *mutable_parameter_block_sizes() = {4, 3, 1};
}

bool BatchedPointingCost::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const double key[8] = {parameters[0][0], parameters[0][1], parameters[0][2], parameters[0][3],
                         parameters[1][0], parameters[1][1], parameters[1][2], parameters[2][0]};
  if (ServeFromCache(key, residuals, jacobians)) return true;
  // The Jacobian is computed with every cost, also when only the cost is asked for: Ceres asks
  // for the cost at a trial point and, when the step is accepted (nearly always here), for the
  // Jacobian at the same point next, which the cache then serves (one pass over the
  // observations per iteration instead of two).
  double n[64] = {}, g[8] = {}, total = 0.0;
  if (!Accumulate(parameters[0], parameters[1], parameters[2][0], true, n, g, &total)) return false;
  std::fill(residuals, residuals + kResiduals, 0.0);
  double root[64];
  Compress(n, g, total, residuals, root);
  double* none[3] = {nullptr, nullptr, nullptr};
  Store(key, residuals, root, jacobians != nullptr ? jacobians : none);
  return true;
}

bool BatchedPointingCost::ServeFromCache(const double* key, double* residuals,
                                         double** jacobians) const {
  // A point within kLinearizationStep of a cached one (e.g. the last, negligible step of a
  // converged solve, or the covariance at that point) is served by the cached linearization
  // r + J dx: exact to first order, and the second-order difference (|dx|^2 ~ 1e-26 relative)
  // is far below the rounding of a full evaluation.
  for (int e = 0; e < 2; ++e) {
    const BatchedCache::Entry& entry = cache_->entries[(cache_->newest + e) % 2];
    if (!entry.valid) continue;
    double dx[8], scale = 1.0, largest = 0.0;
    for (int k = 0; k < 8; ++k) {
      dx[k] = key[k] - entry.key[k];
      scale = std::max(scale, std::abs(entry.key[k]));
      largest = std::max(largest, std::abs(dx[k]));
    }
    if (!(largest <= kLinearizationStep * scale)) continue;
    for (int row = 0; row < kResiduals; ++row) {
      double r = entry.residuals[row];
      for (int b = 0; b < 3 && largest > 0.0; ++b)
        for (int c = 0; c < kSizes[b]; ++c)
          r += entry.jacobians[b][row * kSizes[b] + c] * dx[kOffsets[b] + c];
      residuals[row] = r;
    }
    for (int b = 0; jacobians != nullptr && b < 3; ++b) {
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
    const double w = rho[1];
    // Full 8 x 8 rank-one updates: fixed-size loops the compiler vectorises (cheaper than the
    // triangle, which it does not).
    for (int k = 0; k < rows; ++k) {
      const double* row = j[k];
      const double wr = w * r[k];
      for (int a = 0; a < 8; ++a) {
        const double wa = w * row[a];
        g[a] += wr * row[a];
        for (int b = 0; b < 8; ++b) n[a * 8 + b] += wa * row[b];
      }
    }
  }
  return true;
}

void BatchedPointingCost::Compress(const double* n, const double* g, double total,
                                   double* residuals, double* root) {
  // Jacobi scaling first (M = D^-1 N D^-1, D = sqrt(diag N)), so that the eigen-decomposition
  // does not lose the small directions when the parameters have very different units (e.g. a
  // survey in millimetres): S = sqrt(L) V^T D with M = V L V^T, z = S^-T g.
  Eigen::Matrix<double, 8, 1> d, gv;
  for (int a = 0; a < 8; ++a) {
    d[a] = n[a * 8 + a] > 0.0 ? std::sqrt(n[a * 8 + a]) : 1.0;
    gv[a] = g[a] / d[a];
  }
  Eigen::Matrix<double, 8, 8> scaled;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) scaled(a, b) = 0.5 * (n[a * 8 + b] + n[b * 8 + a]) / (d[a] * d[b]);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 8, 8>> eig(scaled);
  const Eigen::Matrix<double, 8, 1> lambda = eig.eigenvalues();
  const double cutoff = 1e-15 * std::max(lambda.maxCoeff(), 0.0);
  const Eigen::Matrix<double, 8, 1> vg = eig.eigenvectors().transpose() * gv;
  double z_norm2 = 0.0;
  for (int k = 0; k < 8; ++k) {
    const double sl = std::sqrt(lambda[k] > cutoff ? lambda[k] : 0.0);
    for (int c = 0; c < 8; ++c) root[k * 8 + c] = sl * eig.eigenvectors()(c, k) * d[c];
    residuals[k] = sl > 0.0 ? vg[k] / sl : 0.0;
    z_norm2 += residuals[k] * residuals[k];
  }
  residuals[8] = std::sqrt(std::max(0.0, total - z_norm2));
}

void BatchedPointingCost::Store(const double* key, const double* residuals, const double* root,
                                double** jacobians) const {
  cache_->newest = 1 - cache_->newest;  // the older entry is replaced
  BatchedCache::Entry& entry = cache_->entries[cache_->newest];
  for (int b = 0; b < 3; ++b) {
    entry.jacobians[b].resize(kResiduals * kSizes[b]);
    for (int row = 0; row < kResiduals; ++row) {
      for (int c = 0; c < kSizes[b]; ++c) {
        const double v = row < 8 ? root[row * 8 + kOffsets[b] + c] : 0.0;
        entry.jacobians[b][row * kSizes[b] + c] = v;
        if (jacobians[b] != nullptr) jacobians[b][row * kSizes[b] + c] = v;
      }
    }
  }
  std::copy(residuals, residuals + kResiduals, entry.residuals);
  std::copy(key, key + 8, entry.key);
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
