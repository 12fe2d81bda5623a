#include "estimation/pointing_cost.h"

#include <glog/logging.h>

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

// Accumulates N (P x P, row-major), g and the total (robust) cost over the block's observations,
// rows_of(i, r, j) giving observation i's residuals and their rows of P derivatives; false on a
// non-finite cost. N and g over the first W parameters only (the rest left zero).
// Not inlined: a loop of its own compiles better than one inside the large Evaluate().
template <int P, int W, typename RowsOf>
__attribute__((noinline)) bool AccumulateBlock(const std::vector<int>& indices,
                                               const ceres::LossFunction* loss, RowsOf rows_of,
                                               double* n, double* g, double* total) {
  // N += sum w J^T J as a symmetric rank update per batch of rows (up to kBatch: 80 observations),
  // each row scaled by sqrt(w) and stored as a column (Eigen's blocked kernel on the lower
  // triangle: BM_BatchedPass 158 -> 84 ns per observation against an update of the full square
  // per observation); g += w J^T r as the rows are stored.
  constexpr int kBatch = 240;
  Eigen::Matrix<double, P, kBatch> scaled;
  Eigen::Matrix<double, P, P> lower = Eigen::Matrix<double, P, P>::Zero();
  int filled = 0;
  static_assert(W <= P, "N over some of the parameters");
  auto flush = [&] {
    lower.template topLeftCorner<W, W>().template selfadjointView<Eigen::Lower>().rankUpdate(
        scaled.template topRows<W>().leftCols(filled));
    filled = 0;
  };
  double r[3];
  for (int index : indices) {
    // The rows (row-major, rows x P) are written straight into the next columns of `scaled`
    // (column-major P x kBatch: the same layout), then scaled there.
    double* const j = scaled.data() + static_cast<size_t>(filled) * P;
    const int rows = rows_of(index, r, j);
    double sq = 0.0;
    for (int k = 0; k < rows; ++k) sq += r[k] * r[k];
    double rho[3] = {sq, 1.0, 0.0};
    if (loss != nullptr) loss->Evaluate(sq, rho);
    if (!std::isfinite(rho[0])) return false;
    *total += rho[0];
    for (int k = 0; k < rows; ++k) {
      const double wr = rho[1] * r[k];
      for (int a = 0; a < W; ++a) g[a] += wr * j[k * P + a];
    }
    if (loss != nullptr) {                  // without a loss every weight is 1
      const double sw = std::sqrt(rho[1]);  // rho' >= 0: the losses do not decrease
      for (int k = 0; k < rows * P; ++k) j[k] *= sw;
    }
    filled += rows;
    if (filled > kBatch - 3) flush();
  }
  if (filled > 0) flush();
  for (int a = 0; a < P; ++a)
    for (int b = 0; b <= a; ++b) {
      n[a * P + b] += lower(a, b);
      if (b != a) n[b * P + a] += lower(a, b);
    }
  return true;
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

BatchedPointingCost::BatchedPointingCost(const PointingArray* obs,
                                         std::shared_ptr<const std::vector<int>> indices,
                                         AzimuthConvention convention,
                                         const ceres::LossFunction* loss,
                                         std::shared_ptr<BatchedCache> cache, BatchedModel model,
                                         std::shared_ptr<ResidualRecord> record)
    : with_terms_(model != BatchedModel::kPlain),
      range_terms_held_(model == BatchedModel::kTermsRangeHeld),
      cache_(cache ? std::move(cache) : std::make_shared<BatchedCache>()),
      obs_(obs),
      indices_(std::move(indices)),
      convention_(convention),
      loss_(loss),
      record_(std::move(record)) {
  set_num_residuals(num_parameters() + 1);
  if (with_terms_) {
    *mutable_parameter_block_sizes() = {4, 3, 1, 4, 2};
  } else {
    *mutable_parameter_block_sizes() = {4, 3, 1};
  }
}

bool BatchedPointingCost::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const int np = num_parameters();
  double key[BatchedCache::kMaxParameters];
  for (int b = 0; b < num_blocks(); ++b)
    std::copy(parameters[b], parameters[b] + kSizes[b], key + kOffsets[b]);
  if (ServeFromCache(key, residuals, jacobians)) return true;
  // The Jacobian is computed with every cost, also when only the cost is asked for: Ceres asks
  // for the cost at a trial point and, when the step is accepted (nearly always here), for the
  // Jacobian at the same point next, which the cache then serves (one pass over the
  // observations per iteration instead of two).
  double n[14 * 14] = {}, g[14] = {}, total = 0.0, root[14 * 14];
  std::fill(residuals, residuals + np + 1, 0.0);
  // The record's slot is that of the cache entry Store() replaces below; it is not the entry's
  // until this evaluation has noted every observation.
  const int slot = 1 - cache_->newest;
  cache_->entries[slot].recorded = false;
  ResidualRecord* const record = record_ && record_->open ? record_.get() : nullptr;
  if (np == 8) {
    const double* q = parameters[0];
    const double* t = parameters[1];
    const double cd = std::cos(parameters[2][0]), sd = std::sin(parameters[2][0]);
    const bool finite = AccumulateBlock<8, 8>(
        *indices_, loss_,
        [&](int i, double* r, double* j) {
          const PointingObservation o = (*obs_)[i];
          const int rows = EvaluatePointingResidualsAnalytic(o, convention_, q, t, cd, sd, r, j);
          if (record != nullptr) record->Note(slot, i, r, rows, o.angle_scale == 0.0);
          return rows;
        },
        n, g, &total);
    if (!finite) return false;
    CompressNormalEquations<8>(n, g, total, residuals, root);
  } else {
    const TermsPoint at(parameters);
    const auto rows_of = [&](int i, double* r, double* j) {
      const PointingObservation o = (*obs_)[i];
      const int rows = EvaluateTermsRows(at, o, r, j);
      if (record != nullptr) record->Note(slot, i, r, rows, o.angle_scale == 0.0);
      return rows;
    };
    const bool finite = range_terms_held_
                            ? AccumulateBlock<14, 12>(*indices_, loss_, rows_of, n, g, &total)
                            : AccumulateBlock<14, 14>(*indices_, loss_, rows_of, n, g, &total);
    if (!finite) return false;
    CompressNormalEquations<14>(n, g, total, residuals, root);
  }
  double* none[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};
  Store(key, residuals, root, jacobians != nullptr ? jacobians : none);
  CHECK_EQ(cache_->newest, slot);
  if (record != nullptr) {
    cache_->entries[slot].recorded = true;
    cache_->entries[slot].recorded_epoch = record->epoch;
  }
  return true;
}

int BatchedPointingCost::RecordedSlotAt(const SolverState& state) const {
  if (with_terms_ != state.with_terms || record_ == nullptr || !record_->open) return -1;
  // The key as Evaluate() makes it from the blocks.
  const double* blocks[5] = {state.q, state.t, state.d, state.terms, state.range_terms};
  for (int slot = 0; slot < 2; ++slot) {
    const BatchedCache::Entry& entry = cache_->entries[slot];
    if (!entry.valid || !entry.recorded || entry.recorded_epoch != record_->epoch) continue;
    bool same = true;
    for (int b = 0; b < num_blocks(); ++b)
      for (int k = 0; k < kSizes[b]; ++k) same = same && entry.key[kOffsets[b] + k] == blocks[b][k];
    if (same) return slot;
  }
  return -1;
}

bool BatchedPointingCost::ServeFromCache(const double* key, double* residuals,
                                         double** jacobians) const {
  // A point within kLinearizationStep of a cached one (e.g. the last, negligible step of a
  // converged solve, or the covariance at that point) is served by the cached linearization
  // r + J dx: exact to first order, with J^T J's second-order term; what it leaves out, the
  // residuals' curvature times |dx|^2, is far below the rounding of a full evaluation's cost.
  // Measured on blocks of 2,000 of a 1e6-observation survey (ranges 0.1-2 km): the linearized
  // cost differs from a full evaluation by 3e-15 to 3e-14 of it at a step of 9e-10 and 6e-14 at
  // 1.5e-7, as two full evaluations' sums differ by rounding; the curvature's share appears only
  // beyond (2e-13 at 7e-7), so that at 1e-9 it is below 1e-17, and below 1e-15 with ranges a
  // hundred times shorter (the translation's curvature grows as 1 / range^2).
  const int np = num_parameters();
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
      for (int b = 0; b < num_blocks() && largest > 0.0; ++b)
        for (int c = 0; c < kSizes[b]; ++c)
          r += entry.jacobians[b][row * kSizes[b] + c] * dx[kOffsets[b] + c];
      residuals[row] = r;
    }
    for (int b = 0; jacobians != nullptr && b < num_blocks(); ++b) {
      if (jacobians[b] != nullptr)
        std::copy(entry.jacobians[b].begin(), entry.jacobians[b].end(), jacobians[b]);
    }
    return true;
  }
  return false;
}

TermsPoint::TermsPoint(double const* const* blocks)
    : q(blocks[0]),
      t(blocks[1]),
      d(blocks[2]),
      terms(blocks[3]),
      range_terms(blocks[4]),
      frame(MakeAxisFrame(terms)),
      frame_derivatives(MakeAxisFrameDerivatives(frame)) {}

int EvaluateTermsRows(const TermsPoint& at, const PointingObservation& o, double* r,
                      double* jacobian, double* d_azimuth) {
  TermsGeometry geo;
  const int rows =
      EvaluateTermsResiduals(o, at.q, at.t, at.d, at.terms, at.range_terms, at.frame, r, &geo);
  if (jacobian == nullptr) return rows;
  // d residual / d p, and the direction's part (TermsAngleRows()).
  double angle_rows[2][5];
  TermsAngleRows(o, at.frame, at.frame_derivatives, geo, angle_rows);
  const double s = o.angle_scale;
  const bool position = !o.reference_is_direction;
  double g[3][3];
  GnomonicGradientInPoint(geo.p, geo.m, geo.ta, geo.te, geo.pa, geo.pe, geo.pm, s, rows == 3,
                          geo.norm, o.range_scale, g);
  double dp[3][4];
  PointJacobianForUnitQuaternion(o, at.q, geo.v_cross_x, dp);
  for (int k = 0; k < rows; ++k) {
    double* row = jacobian + 14 * k;
    for (int c = 0; c < 4; ++c)
      row[c] = g[k][0] * dp[0][c] + g[k][1] * dp[1][c] + g[k][2] * dp[2][c];
    for (int c = 0; c < 3; ++c) row[4 + c] = position ? -g[k][c] : 0.0;
    for (int c = 0; c < 5; ++c)  // d (7) and CA, NPAE, TF, TX (8..11)
      row[7 + c] = k < 2 ? angle_rows[k][c] : 0.0;
    row[12] = k == 2 ? -o.range_scale : 0.0;                   // RC
    row[13] = k == 2 ? -o.range_scale * o.gimbal_range : 0.0;  // RS (a fraction)
    // Turning the reading by da turns the measured frame about z: r(a + da, p) = r(a, Rz(da) p).
    if (d_azimuth != nullptr) d_azimuth[k] = -g[k][0] * geo.p[1] + g[k][1] * geo.p[0];
  }
  ApplyElevationWhitening(o, rows, 14, jacobian);
  if (d_azimuth != nullptr) ApplyElevationWhitening(o, rows, 1, d_azimuth);
  return rows;
}

int EvaluateFirstOrderRows(const TermsPoint& at, const double* first_order,
                           const std::vector<double>& basis, const PointingObservation& o,
                           double* r, double* jacobian) {
  const int n = static_cast<int>(basis.size() / 2), width = 14 + n;
  double d_az = 0.0, d_el = 0.0;
  for (int j = 0; j < n; ++j) {
    d_az += basis[2 * j] * first_order[j];
    d_el += basis[2 * j + 1] * first_order[j];
  }
  const double d = at.d[0] + d_el;
  TermsPoint shifted = at;
  shifted.d = &d;
  const PointingObservation moved = WithAzimuthShift(o, d_az);
  if (jacobian == nullptr) return EvaluateTermsRows(shifted, moved, r, nullptr);
  double rows14[3 * 14], d_azimuth[3];
  const int rows = EvaluateTermsRows(shifted, moved, r, rows14, d_azimuth);
  for (int k = 0; k < rows; ++k) {
    double* row = jacobian + width * k;
    std::copy(rows14 + 14 * k, rows14 + 14 * (k + 1), row);
    for (int j = 0; j < n; ++j)
      row[14 + j] = d_azimuth[k] * basis[2 * j] + rows14[14 * k + 7] * basis[2 * j + 1];
  }
  return rows;
}

namespace {

// Blocks q (4), t (3), d (1), terms (4), range terms (2), first-order terms (N).
class FirstOrderTermsCost : public ceres::CostFunction {
 public:
  FirstOrderTermsCost(const PointingObservation& o, const std::vector<int>& ids)
      : obs_(o), basis_(FirstOrderBasisOf(o, ids)) {
    set_num_residuals(NumPointingResiduals(o));
    for (int size : {4, 3, 1, 4, 2}) mutable_parameter_block_sizes()->push_back(size);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(ids.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const TermsPoint at(parameters);
    const int width = 14 + static_cast<int>(basis_.size() / 2);
    std::vector<double> rows(jacobians != nullptr ? 3 * width : 0);
    const int n = EvaluateFirstOrderRows(at, parameters[5], basis_, obs_, residuals,
                                         jacobians != nullptr ? rows.data() : nullptr);
    if (jacobians == nullptr) return true;
    const int offsets[6] = {0, 4, 7, 8, 12, 14};
    for (int b = 0; b < 6; ++b) {
      if (jacobians[b] == nullptr) continue;
      const int size = parameter_block_sizes()[b];
      for (int k = 0; k < n; ++k)
        for (int c = 0; c < size; ++c)
          jacobians[b][k * size + c] = rows[k * width + offsets[b] + c];
    }
    return true;
  }

 private:
  PointingObservation obs_;
  std::vector<double> basis_;  // the terms' unit corrections here (FirstOrderBasisOf())
};

}  // namespace

ceres::CostFunction* MakeFirstOrderTermsCost(const PointingObservation& o,
                                             const std::vector<int>& ids) {
  return new FirstOrderTermsCost(o, ids);
}

void BatchedPointingCost::Store(const double* key, const double* residuals, const double* root,
                                double** jacobians) const {
  const int np = num_parameters();
  cache_->newest = 1 - cache_->newest;  // the older entry is replaced
  BatchedCache::Entry& entry = cache_->entries[cache_->newest];
  for (int b = 0; b < num_blocks(); ++b) {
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
