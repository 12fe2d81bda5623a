#include "reliability.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <cmath>
#include <memory>

#include "eocal/angles.h"
#include "large_array.h"
#include "parallel.h"
#include "pointing_cost.h"

namespace eocal {
namespace internal {

namespace {

// At most the 3 rotation, 3 translation, pitch offset, 4 axis and 2 range coordinates.
constexpr int kMaxTangent = 13;

// The whitened residuals and their Jacobian rows over the tangent coordinates (as the problem's
// manifolds define them: the quaternion's 3-dimensional tangent, the free coordinates only).
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, 3, kMaxTangent>;

// The map from the 8 ambient derivatives without terms (q 4, t 3, d) to the tangent coordinates
// (8 x tangent size, column a = tangent coordinate a).
Eigen::MatrixXd AmbientToTangent(const Tangent& tangent, const double* plus) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(8, tangent.size());
  for (int a = 0; a < tangent.size(); ++a) {
    const int i = tangent.index[a];
    switch (tangent.block[a]) {
      case Tangent::kRotation:
        for (int c = 0; c < 4; ++c) m(c, a) = plus[c * 3 + i];
        break;
      case Tangent::kTranslation:
        m(4 + i, a) = 1.0;
        break;
      case Tangent::kPitchOffset:
        m(7, a) = 1.0;
        break;
      default:
        LOG(FATAL) << "axis or range terms have no ambient row without terms";
    }
  }
  return m;
}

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
    const double* blocks[5] = {state.q, state.t, state.d, state.terms, state.range_terms};
    double j[3 * 14];
    k = EvaluateTermsRows(o, blocks, r, j);
    for (int row = 0; row < k; ++row) {
      const double* a = j + row * 14;
      for (int c = 0; c < 4; ++c) jq[row * 4 + c] = a[c];
      for (int c = 0; c < 3; ++c) jt[row * 3 + c] = a[4 + c];
      jd[row] = a[7];
      for (int c = 0; c < 4; ++c) ja[row * 4 + c] = a[8 + c];
      for (int c = 0; c < 2; ++c) jr[row * 2 + c] = a[12 + c];
    }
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

namespace {

// The tests of one observation's residual components.
struct ComponentTests {
  double w[3] = {NAN, NAN, NAN};                // az, el, range components
  double redundancy[3] = {NAN, NAN, NAN};       // in [0, 1]
  double sqrt_redundancy[3] = {NAN, NAN, NAN};  // its square root, taken once
  int rows = 0;

  int WorstComponent() const {  // the component of largest |w|
    int worst = 0;
    for (int k = 1; k < rows; ++k)
      if (std::abs(w[k]) > std::abs(w[worst])) worst = k;
    return worst;
  }
};

// One observation's MDB of its angles (arcsec on the sky, the larger), of its range (length
// unit; NaN without), its bias-to-noise ratio and smallest redundancy number.
void Reliability(const ComponentTests& t, const PointingObservation& o, double delta0,
                 double* mdb_angle, double* mdb_range, double* bnr, double* r_min) {
  *mdb_angle = 0.0, *mdb_range = NAN, *bnr = 0.0, *r_min = 1.0;
  for (int k = 0; k < t.rows; ++k) {
    const double r = t.redundancy[k];
    *r_min = std::min(*r_min, r);
    const double mdb_sigmas = r > 1e-12 ? delta0 / t.sqrt_redundancy[k] : INFINITY;
    *bnr = std::max(*bnr, r > 1e-12 ? delta0 * std::sqrt((1.0 - r) / r) : INFINITY);
    if (k < 2) {
      *mdb_angle = std::max(*mdb_angle, mdb_sigmas / o.angle_scale * kArcsecPerRad);
    } else {
      *mdb_range = mdb_sigmas / o.range_scale;
    }
  }
}

void Merge(const TestExtremes& a, TestExtremes* into) {
  if (a.worst >= 0 && (into->worst < 0 || a.worst_abs_w > into->worst_abs_w))
    into->worst = a.worst, into->worst_abs_w = a.worst_abs_w;
  into->num_beyond += a.num_beyond;
  into->min_redundancy = std::min(into->min_redundancy, a.min_redundancy);
  into->max_mdb_arcsec = std::max(into->max_mdb_arcsec, a.max_mdb_arcsec);
  into->max_bnr = std::max(into->max_bnr, a.max_bnr);
  for (int k = 0; k < kNumParameters; ++k)
    into->max_parameter_effect[k] =
        std::max(into->max_parameter_effect[k], a.max_parameter_effect[k]);
}

}  // namespace

namespace {

// Observation i's tests from its components' into *x and (when not null) (*tests)[i].
void RecordTests(const ComponentTests& t, const PointingObservation& o, int i,
                 const WTestCritical& critical, TestExtremes* x,
                 std::vector<ObservationTest>* tests) {
  const double signed_w = t.w[t.WorstComponent()];
  const double w = std::abs(signed_w);
  if (x->worst < 0 || w > x->worst_abs_w) x->worst = i, x->worst_abs_w = w;
  x->num_beyond += w > critical.critical_value;
  ObservationTest test;
  test.w = signed_w;
  Reliability(t, o, critical.delta0, &test.mdb_arcsec, &test.mdb_range, &test.bnr,
              &test.redundancy);
  x->min_redundancy = std::min(x->min_redundancy, test.redundancy);
  x->max_mdb_arcsec = std::max(x->max_mdb_arcsec, test.mdb_arcsec);
  x->max_bnr = std::max(x->max_bnr, test.bnr);
  if (tests != nullptr) (*tests)[i] = test;
}

// Component k's redundancy from h = a N^+ a^T and its w from the residual r; its external
// reliability (a bias of one MDB, delta0 / sqrt(redundancy) whitened, shifts the parameters by
// shift_per_bias times that) into x->max_parameter_effect.
template <typename Shift>
void TestComponent(int k, double h, double r, const Shift& shift_per_bias, double delta0,
                   ComponentTests* t, TestExtremes* x) {
  t->redundancy[k] = std::min(1.0, std::max(0.0, 1.0 - h));
  t->sqrt_redundancy[k] = std::sqrt(t->redundancy[k]);
  t->w[k] = t->redundancy[k] > 1e-12 ? r / t->sqrt_redundancy[k] : 0.0;
  if (!(t->redundancy[k] > 1e-12)) return;
  const double mdb = delta0 / t->sqrt_redundancy[k];
  for (int p = 0; p < kNumParameters; ++p)
    x->max_parameter_effect[p] =
        std::max(x->max_parameter_effect[p], std::abs(shift_per_bias[p] * mdb));
}

// The tests of the observations [begin, end) with use[i] into *x (and *tests), any tangent.
void TestRange(const PointingArray& obs, AzimuthConvention convention, const SolverState& state,
               const Tangent& tangent, const double* plus, const Eigen::MatrixXd& normal_inverse,
               const std::vector<bool>& use, const WTestCritical& critical,
               const Eigen::MatrixXd& tangent_to_parameters, int begin, int end, TestExtremes* x,
               std::vector<ObservationTest>* tests) {
  // Bounded sizes throughout: no heap allocation per component.
  using Row = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxTangent>;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTangent, kMaxTangent> ninv =
      normal_inverse;
  const Eigen::Matrix<double, kNumParameters, Eigen::Dynamic, 0, kNumParameters, kMaxTangent> g =
      tangent_to_parameters;
  Rows rows;
  double r[3];
  for (int i = begin; i < end; ++i) {
    if (!use[i]) continue;
    ComponentTests t;
    t.rows = TangentRows(obs[i], convention, state, tangent, plus, r, &rows);
    for (int k = 0; k < t.rows; ++k) {
      // N^+ a: the shift of the tangent coordinates per unit (whitened) bias of the component.
      const Row v = rows.row(k) * ninv;
      const Eigen::Matrix<double, kNumParameters, 1> shift = g * v.transpose();
      TestComponent(k, v.dot(rows.row(k)), r[k], shift, critical.delta0, &t, x);
    }
    RecordTests(t, obs[i], i, critical, x, tests);
  }
}

// The same without terms (the common case), from each observation's 8 ambient derivatives a
// (q 4, t 3, d) and the tangent map T (8 x tangent): h = a (T N^+ T^T) a^T and the parameter
// shifts per unit bias (g N^+ T^T) a^T, both 8 x 8 products formed once (zero-padded), the
// pitch offset's cos and sin once.
void TestRangeWithoutTerms(const PointingArray& obs, AzimuthConvention convention,
                           const SolverState& state, const Tangent& tangent, const double* plus,
                           const Eigen::MatrixXd& ninv, const std::vector<bool>& use,
                           const WTestCritical& critical, const Eigen::MatrixXd& g, int begin,
                           int end, TestExtremes* x, std::vector<ObservationTest>* tests) {
  const Eigen::MatrixXd to_tangent = AmbientToTangent(tangent, plus);  // 8 x tangent
  const Eigen::Matrix<double, 8, 8> q = to_tangent * ninv * to_tangent.transpose();
  static_assert(kNumParameters <= 8, "the shifts' columns are the parameters, zero-padded to 8");
  Eigen::Matrix<double, 8, 8> shifts = Eigen::Matrix<double, 8, 8>::Zero();
  shifts.leftCols<kNumParameters>() = to_tangent * ninv * g.transpose();
  const double cd = std::cos(state.d[0]), sd = std::sin(state.d[0]);
  Eigen::Matrix<double, 3, 8, Eigen::RowMajor> a;
  double r[3];
  for (int i = begin; i < end; ++i) {
    if (!use[i]) continue;
    ComponentTests t;
    a.row(2).setZero();  // an observation without range has two rows
    t.rows = EvaluatePointingResidualsAnalytic(obs[i], convention, state.q, state.t, cd, sd, r,
                                               a.data());
    const Eigen::Matrix<double, 3, 8, Eigen::RowMajor> aq = a * q, shift = a * shifts;
    for (int k = 0; k < t.rows; ++k)
      TestComponent(k, aq.row(k).dot(a.row(k)), r[k], shift.row(k), critical.delta0, &t, x);
    RecordTests(t, obs[i], i, critical, x, tests);
  }
}

}  // namespace

TestExtremes TestObservations(const PointingArray& obs, AzimuthConvention convention,
                              const SolverState& state, const Tangent& tangent,
                              const Eigen::MatrixXd& tangent_normal_inverse,
                              const std::vector<bool>& use, const WTestCritical& critical,
                              const Eigen::MatrixXd& tangent_to_parameters, int num_threads,
                              std::vector<ObservationTest>* tests) {
  if (tests != nullptr) {
    ReserveLarge(tests, obs.size(), num_threads);  // 40 MB at 1e6
    tests->assign(obs.size(), ObservationTest());
  }
  double plus[4 * 3];  // the quaternion manifold's Plus Jacobian at the state, row-major 4 x 3
  ceres::QuaternionManifold().PlusJacobian(state.q, plus);
  CHECK_LE(tangent.size(), kMaxTangent);
  const int n = static_cast<int>(obs.size());
  const int chunks = NumChunks(n, num_threads);
  std::vector<TestExtremes> partial(chunks);
  ParallelForChunks(n, chunks, [&](int chunk, int begin, int end) {
    TestExtremes local;  // on this thread's stack: no cache line shared with another chunk's
    if (!state.with_terms) {
      TestRangeWithoutTerms(obs, convention, state, tangent, plus, tangent_normal_inverse, use,
                            critical, tangent_to_parameters, begin, end, &local, tests);
    } else {
      TestRange(obs, convention, state, tangent, plus, tangent_normal_inverse, use, critical,
                tangent_to_parameters, begin, end, &local, tests);
    }
    partial[chunk] = local;
  });
  TestExtremes all;
  for (const TestExtremes& p : partial) Merge(p, &all);
  return all;
}

void FillTests(const std::vector<ObservationTest>& tests, const TestExtremes& extremes,
               RefineSummary* summary, RefineResult* result) {
  summary->num_beyond_critical = extremes.num_beyond;
  summary->min_redundancy = extremes.min_redundancy;
  summary->max_mdb_arcsec = extremes.max_mdb_arcsec;
  summary->max_bnr = extremes.max_bnr;
  summary->max_parameter_effect = extremes.max_parameter_effect;
  for (size_t i = 0; i < tests.size() && i < result->residuals.size(); ++i) {
    const ObservationTest& t = tests[i];
    ObservationResidual& o = result->residuals[i];
    o.w = t.w, o.redundancy = t.redundancy, o.mdb_arcsec = t.mdb_arcsec;
    o.mdb_range = t.mdb_range, o.bnr = t.bnr;
  }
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
