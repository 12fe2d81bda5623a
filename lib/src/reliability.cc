#include "reliability.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <cmath>
#include <memory>

#include "eocal/angles.h"
#include "parallel.h"
#include "pointing_cost.h"

namespace eocal {
namespace internal {

int ObservationTest::WorstComponent() const {
  int worst = 0;
  for (int k = 1; k < rows; ++k)
    if (std::abs(w[k]) > std::abs(w[worst])) worst = k;
  return worst;
}

namespace {

// At most the 3 rotation, 3 translation, pitch offset, 4 axis and 2 range coordinates.
constexpr int kMaxTangent = 13;

// The whitened residuals and their Jacobian rows over the tangent coordinates (as the problem's
// manifolds define them: the quaternion's 3-dimensional tangent, the free coordinates only).
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, 3, kMaxTangent>;

int TangentRows(const PointingObservation& o, AzimuthConvention convention,
                const SolverState& state, const Tangent& tangent, const double* plus, double* r,
                Rows* rows) {
  // Ambient Jacobians of the parameter blocks q (4), t (3), d (1), terms (4), range terms (2).
  double jq[3 * 4], jt[3 * 3], jd[3], ja[3 * 4], jr[3 * 2];
  int k = 0;
  if (!state.with_terms) {
    double j[3 * 8];
    k = EvaluatePointingResidualsAnalytic(o, convention, state.q, state.t, std::cos(state.d[0]),
                                          std::sin(state.d[0]), r, j);
    for (int row = 0; row < k; ++row) {
      for (int c = 0; c < 4; ++c) jq[row * 4 + c] = j[row * 8 + c];
      for (int c = 0; c < 3; ++c) jt[row * 3 + c] = j[row * 8 + 4 + c];
      jd[row] = j[row * 8 + 7];
    }
  } else {
    const std::unique_ptr<ceres::CostFunction> cost(MakePointingTermsCost(o));
    k = cost->num_residuals();
    const double* params[5] = {state.q, state.t, state.d, state.terms, state.range_terms};
    double* jac[5] = {jq, jt, jd, ja, jr};
    cost->Evaluate(params, r, jac);
  }
  rows->resize(k, tangent.size());
  for (int a = 0; a < tangent.size(); ++a) {
    const int i = tangent.index[a];
    for (int row = 0; row < k; ++row) {
      double v = 0.0;
      switch (tangent.block[a]) {
        case Tangent::kRotation:
          for (int c = 0; c < 4; ++c) v += jq[row * 4 + c] * plus[c * 3 + i];
          break;
        case Tangent::kTranslation:
          v = jt[row * 3 + i];
          break;
        case Tangent::kPitchOffset:
          v = jd[row];
          break;
        case Tangent::kAxisTerms:
          v = ja[row * 4 + i];
          break;
        case Tangent::kRangeTerms:
          v = jr[row * 2 + i];
          break;
      }
      (*rows)(row, a) = v;
    }
  }
  return k;
}

}  // namespace

std::vector<ObservationTest> TestObservations(const PointingArray& obs,
                                              AzimuthConvention convention,
                                              const SolverState& state, const Tangent& tangent,
                                              const Eigen::MatrixXd& tangent_normal_inverse,
                                              const std::vector<bool>& use, int num_threads) {
  std::vector<ObservationTest> out(obs.size());
  double plus[4 * 3];  // the quaternion manifold's Plus Jacobian at the state, row-major 4 x 3
  ceres::QuaternionManifold().PlusJacobian(state.q, plus);
  CHECK_LE(tangent.size(), kMaxTangent);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTangent, kMaxTangent> ninv =
      tangent_normal_inverse;
  ParallelFor(static_cast<int>(obs.size()), num_threads, [&](int begin, int end) {
    Rows rows;
    double r[3];
    for (int i = begin; i < end; ++i) {
      if (!use[i]) continue;
      ObservationTest& t = out[i];
      t.rows = TangentRows(obs[i], convention, state, tangent, plus, r, &rows);
      for (int k = 0; k < t.rows; ++k) {
        const double h = rows.row(k).dot(rows.row(k) * ninv);
        t.redundancy[k] = std::min(1.0, std::max(0.0, 1.0 - h));
        t.w[k] = t.redundancy[k] > 1e-12 ? r[k] / std::sqrt(t.redundancy[k]) : 0.0;
      }
    }
  });
  return out;
}

void FillTests(const PointingArray& obs, const std::vector<ObservationTest>& tests,
               RefineSummary* summary, RefineResult* result) {
  if (tests.empty()) return;
  const double delta0 = summary->w_test.delta0;
  double min_r = 1.0;
  summary->num_beyond_critical = 0;
  for (size_t i = 0; i < tests.size() && i < obs.size(); ++i) {
    const ObservationTest& t = tests[i];
    if (t.rows == 0) continue;
    const int worst = t.WorstComponent();
    if (!t.rejected)
      summary->num_beyond_critical += std::abs(t.w[worst]) > summary->w_test.critical_value;
    double r_min = 1.0, mdb_angle = 0.0, mdb_range = NAN, bnr = 0.0;
    for (int k = 0; k < t.rows; ++k) {
      const double r = t.redundancy[k];
      r_min = std::min(r_min, r);
      const double mdb_sigmas = r > 1e-12 ? delta0 / std::sqrt(r) : INFINITY;
      bnr = std::max(bnr, r > 1e-12 ? delta0 * std::sqrt((1.0 - r) / r) : INFINITY);
      if (k < 2) {
        mdb_angle = std::max(mdb_angle, mdb_sigmas / obs[i].angle_scale * kArcsecPerRad);
      } else {
        mdb_range = mdb_sigmas / obs[i].range_scale;
      }
    }
    if (!t.rejected) {
      min_r = std::min(min_r, r_min);
      summary->max_mdb_arcsec = std::max(summary->max_mdb_arcsec, mdb_angle);
      summary->max_bnr = std::max(summary->max_bnr, bnr);
    }
    if (i >= result->residuals.size()) continue;
    ObservationResidual& o = result->residuals[i];
    o.w = t.w[worst];
    o.redundancy = r_min;
    o.mdb_arcsec = mdb_angle;
    o.mdb_range = mdb_range;
    o.bnr = bnr;
  }
  summary->min_redundancy = min_r;
  for (int i : result->rejected)
    if (i < static_cast<int>(result->residuals.size())) result->residuals[i].rejected = true;
}

int NumTestedComponents(const PointingArray& obs, const std::vector<bool>& use) {
  int n = 0;
  for (size_t i = 0; i < obs.size(); ++i)
    if (use[i]) n += NumPointingResiduals(obs[i]);
  return n;
}

}  // namespace internal
}  // namespace eocal
