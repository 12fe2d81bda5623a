#include "estimation/reliability.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "base/large_array.h"
#include "base/parallel.h"
#include "eocal/angles.h"
#include "estimation/pointing_cost.h"

namespace eocal {
namespace internal {

namespace {

// The map from the P ambient derivatives (q 4, t 3, d and, with terms, CA, NPAE, TF, TX, RC, RS)
// to the tangent coordinates (as the problem's manifolds define them: the quaternion's
// 3-dimensional tangent, the free coordinates only): P x tangent size, column a = tangent
// coordinate a.
Eigen::MatrixXd AmbientToTangent(const Tangent& tangent, const double* plus, int num_ambient) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(num_ambient, tangent.size());
  for (int a = 0; a < tangent.size(); ++a) {
    const int i = tangent.index[a];
    int row = -1;
    switch (tangent.block[a]) {
      case Tangent::kRotation:
        for (int c = 0; c < 4; ++c) m(c, a) = plus[c * 3 + i];
        continue;
      case Tangent::kTranslation:
        row = 4 + i;
        break;
      case Tangent::kPitchOffset:
        row = 7;
        break;
      case Tangent::kAxisTerms:
        row = 8 + i;
        break;
      case Tangent::kRangeTerms:
        row = 12 + i;
        break;
      case Tangent::kFirstOrderTerms:
        row = 14 + i;
        break;
    }
    CHECK_LT(row, num_ambient) << "axis or range terms have no ambient row without terms";
    m(row, a) = 1.0;
  }
  return m;
}

}  // namespace

// ComponentTests::WorstComponent() and Reliability() (reliability.h): shared with the network's
// tests (network_solve.cc).
int ComponentTests::WorstComponent() const {
  int worst = 0;
  for (int k = 1; k < rows; ++k)
    if (std::abs(w[k]) > std::abs(w[worst])) worst = k;
  return worst;
}

void Reliability(const ComponentTests& t, const PointingObservation& o, double delta0,
                 double* mdb_angle, double* mdb_range, double* bnr, double* r_min) {
  *mdb_angle = 0.0, *mdb_range = NAN, *bnr = 0.0, *r_min = 1.0;
  for (int k = 0; k < t.rows; ++k) {
    const double r = t.redundancy[k];
    *r_min = std::min(*r_min, r);
    const double mdb_sigmas = r > 1e-12 ? delta0 / t.sqrt_redundancy[k] : INFINITY;
    *bnr = std::max(*bnr, r > 1e-12 ? delta0 * std::sqrt((1.0 - r) / r) : INFINITY);
    if (k < 2) {  // the elevation's scale is angle_scale el_ratio (pointing_residual.h)
      const double scale = k == 1 ? o.angle_scale * o.el_ratio : o.angle_scale;
      *mdb_angle = std::max(*mdb_angle, mdb_sigmas / scale * kArcsecPerRad);
    } else {
      *mdb_range = mdb_sigmas / o.range_scale;
    }
  }
}

namespace {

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

// Observation o's residuals r and their P ambient derivatives a (3 x P, row-major; rows beyond
// the residuals left as they are): the batched solve's rows, without terms (P = 8: q, t, d) or
// with (P = 14). Returns the number of residuals.
struct AmbientRows {
  AmbientRows(AzimuthConvention c, const SolverState& s, double const* const* blocks)
      : convention(c), at(s), terms(blocks) {}
  int operator()(const PointingObservation& o, double* r, double* a) const {
    const SolverState& s = *at.state;
    if (!s.with_terms)
      return EvaluatePointingResidualsAnalytic(o, convention, s.q, s.t, at.cos_d, at.sin_d, r, a);
    if (s.has_first_order())
      return EvaluateFirstOrderRows(terms, s.first_order.data(),
                                    FirstOrderBasisOf(o, s.first_order_ids), o, r, a);
    return EvaluateTermsRows(terms, o, r, a);
  }
  AzimuthConvention convention;
  EvaluationPoint at;  // without terms
  TermsPoint terms;    // with
};

// The tests of the observations [begin, end) with use[i] into *x (and *tests), from each
// observation's P ambient derivatives a and the tangent map T (P x tangent): h = a (T N^+ T^T)
// a^T and the parameter shifts per unit bias (g N^+ T^T) a^T, both products formed once (the
// shifts zero-padded to 8 columns). The products run over the first W ambient columns: the rows
// of T beyond are zero (the range terms, when held).
template <int P, int W = P>
void TestRangeOfModel(const PointingArray& obs, const AmbientRows& rows_of, const Tangent& tangent,
                      const double* plus, const Eigen::MatrixXd& ninv, const std::vector<bool>& use,
                      const WTestCritical& critical, const Eigen::MatrixXd& g, int begin, int end,
                      TestExtremes* x, std::vector<ObservationTest>* tests) {
  static_assert(W <= P, "the products' columns are some of the ambient ones");
  const Eigen::MatrixXd to_tangent = AmbientToTangent(tangent, plus, P);  // P x tangent
  CHECK(to_tangent.bottomRows(P - W).isZero(0.0)) << "a free coordinate beyond the first " << W;
  const Eigen::Matrix<double, W, W> q =
      to_tangent.topRows(W) * ninv * to_tangent.topRows(W).transpose();
  static_assert(kNumParameters <= 8, "the shifts' columns are the parameters, zero-padded to 8");
  Eigen::Matrix<double, W, 8> shifts = Eigen::Matrix<double, W, 8>::Zero();
  shifts.template leftCols<kNumParameters>() = to_tangent.topRows(W) * ninv * g.transpose();
  Eigen::Matrix<double, 3, P, Eigen::RowMajor> a;
  double r[3];
  for (int i = begin; i < end; ++i) {
    if (!use[i]) continue;
    ComponentTests t;
    a.row(2).setZero();  // an observation without range has two rows
    t.rows = rows_of(obs[i], r, a.data());
    // Coefficient-based products (Eigen would pack the operands of the wider ones for its
    // blocked kernel, per observation).
    const auto aw = a.template leftCols<W>();
    const Eigen::Matrix<double, 3, W, Eigen::RowMajor> aq = aw.lazyProduct(q);
    const Eigen::Matrix<double, 3, 8, Eigen::RowMajor> shift = aw.lazyProduct(shifts);
    for (int k = 0; k < t.rows; ++k)
      TestComponent(k, aq.row(k).dot(aw.row(k)), r[k], shift.row(k), critical.delta0, &t, x);
    RecordTests(t, obs[i], i, critical, x, tests);
  }
}

// The same with first-order terms: 14 + N ambient columns, sized at run time (star runs: small).
void TestRangeWithFirstOrder(const PointingArray& obs, const AmbientRows& rows_of,
                             const Tangent& tangent, const double* plus,
                             const Eigen::MatrixXd& ninv, const std::vector<bool>& use,
                             const WTestCritical& critical, const Eigen::MatrixXd& g, int begin,
                             int end, TestExtremes* x, std::vector<ObservationTest>* tests) {
  const int width = 14 + static_cast<int>(rows_of.at.state->first_order.size());
  const Eigen::MatrixXd to_tangent = AmbientToTangent(tangent, plus, width);
  const Eigen::MatrixXd q = to_tangent * ninv * to_tangent.transpose();
  Eigen::MatrixXd shifts = Eigen::MatrixXd::Zero(width, 8);
  shifts.leftCols(kNumParameters) = to_tangent * ninv * g.transpose();
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> a(3, width);
  double r[3];
  for (int i = begin; i < end; ++i) {
    if (!use[i]) continue;
    ComponentTests t;
    a.row(2).setZero();
    t.rows = rows_of(obs[i], r, a.data());
    const Eigen::MatrixXd aq = a * q;
    const Eigen::MatrixXd shift = a * shifts;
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
  const double* blocks[5] = {state.q, state.t, state.d, state.terms, state.range_terms};
  const AmbientRows rows_of(convention, state, blocks);
  const bool range_terms_free =
      std::count(tangent.block.begin(), tangent.block.end(), Tangent::kRangeTerms) > 0;
  const int n = static_cast<int>(obs.size());
  const int chunks = NumChunks(n, num_threads);
  std::vector<TestExtremes> partial(chunks);
  ParallelForChunks(n, chunks, [&](int chunk, int begin, int end) {
    TestExtremes local;  // on this thread's stack: no cache line shared with another chunk's
    if (state.has_first_order()) {
      TestRangeWithFirstOrder(obs, rows_of, tangent, plus, tangent_normal_inverse, use, critical,
                              tangent_to_parameters, begin, end, &local, tests);
    } else if (!state.with_terms) {
      TestRangeOfModel<8>(obs, rows_of, tangent, plus, tangent_normal_inverse, use, critical,
                          tangent_to_parameters, begin, end, &local, tests);
    } else if (range_terms_free) {
      TestRangeOfModel<14>(obs, rows_of, tangent, plus, tangent_normal_inverse, use, critical,
                           tangent_to_parameters, begin, end, &local, tests);
    } else {  // the common case: axis terms only, the last two ambient columns unused
      TestRangeOfModel<14, 12>(obs, rows_of, tangent, plus, tangent_normal_inverse, use, critical,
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

TestOutcome TestAndSnoop(const RefineOptions& options, const ProblemBuilder& builder,
                         const PointingArray& obs, AzimuthConvention convention,
                         bool directions_only, FitState* fit, SolveLog* log) {
  TestOutcome out;
  // Per-observation tests only when there are residuals to put them in.
  std::vector<ObservationTest>* keep = options.compute_residuals ? &out.tests : nullptr;
  std::vector<std::pair<int, ObservationTest>> at_rejection;
  while (true) {
    const Uncertainty& u = fit->uncertainty;
    out.w_test = WTestCriticalValue(options.w_test_alpha, NumTestedComponents(obs, fit->use),
                                    options.test_power);
    out.extremes = TestObservations(
        obs, convention, fit->state, u.tangent, u.normal_inverse, fit->use, out.w_test,
        TangentToParameters(fit->state, u.tangent, convention), options.num_threads, keep);
    const int worst =
        out.extremes.worst_abs_w > out.w_test.critical_value ? out.extremes.worst : -1;
    if (worst < 0 || !options.data_snooping ||
        static_cast<int>(out.rejected.size()) >= options.max_rejected)
      break;
    fit->use[worst] = false;
    out.rejected.push_back(worst);
    if (keep != nullptr) at_rejection.emplace_back(worst, out.tests[worst]);
    fit->problem = builder.BuildAndSolve(&fit->state, fit->use, nullptr, log);
    fit->uncertainty = AnalyzeUncertainty(options, builder, fit->problem.get(), obs, fit->use,
                                          directions_only, convention, &fit->state);
  }
  for (const auto& [i, test] : at_rejection) out.tests[i] = test;
  return out;
}

}  // namespace internal
}  // namespace eocal
