#include "estimation/identifiability.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace eocal {
namespace internal {
namespace {

std::string DescribeCombination(const Eigen::VectorXd& scaled,
                                const std::vector<std::string>& names) {
  std::string d;
  for (int a = 0; a < scaled.size(); ++a) {
    if (std::abs(scaled[a]) < 0.05) continue;
    char buf[128];
    std::snprintf(buf, sizeof(buf), "%s%+.2f %s", d.empty() ? "" : " ", scaled[a],
                  names[a].c_str());
    d += buf;
  }
  return "combination " + d;
}

}  // namespace

bool IdentifiabilityAnalysis::IsCoordinateDetermined(int a) const {
  for (const Eigen::VectorXd& n : null_vectors)
    if (std::abs(n[a]) > 1e-6) return false;
  return true;
}

bool IdentifiabilityAnalysis::IsEstimable(const Eigen::VectorXd& row) const {
  if (!(row.norm() > 0.0)) return false;
  for (const Eigen::VectorXd& n : null_vectors)
    if (std::abs(row.dot(n)) > 1e-6 * row.norm()) return false;
  return true;
}

IdentifiabilityAnalysis AnalyzeIdentifiability(const Eigen::MatrixXd& normal,
                                               const std::vector<std::string>& names,
                                               double rank_tolerance) {
  IdentifiabilityAnalysis out;
  const int nt = static_cast<int>(normal.rows());
  if (nt == 0) return out;
  // Column scaling: the eigenvalues of the scaled normal matrix are the squared singular values
  // of the column-scaled Jacobian. A column with (numerically) no effect is left unscaled.
  Eigen::VectorXd col_scale = normal.diagonal().cwiseMax(0.0).cwiseSqrt();
  const double max_scale = col_scale.maxCoeff();
  std::vector<bool> zero_column(nt);
  for (int k = 0; k < nt; ++k) {
    zero_column[k] = !(col_scale[k] > 1e-14 * max_scale);
    if (zero_column[k]) col_scale[k] = 1.0;
  }
  Eigen::MatrixXd scaled(nt, nt);
  for (int a = 0; a < nt; ++a)
    for (int b = 0; b < nt; ++b)
      scaled(a, b) =
          (zero_column[a] || zero_column[b]) ? 0.0 : normal(a, b) / (col_scale[a] * col_scale[b]);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  const Eigen::VectorXd ev = eig.eigenvalues();  // ascending
  const double emax = std::max(ev.maxCoeff(), 1e-300);
  out.pseudo_inverse = Eigen::MatrixXd::Zero(nt, nt);
  for (int k = 0; k < nt; ++k) {
    const double rel_sv = std::sqrt(std::max(ev[k], 0.0) / emax);
    if (rel_sv < rank_tolerance) {
      const Eigen::VectorXd ns = eig.eigenvectors().col(k);
      out.null_vectors.push_back(ns.cwiseQuotient(col_scale).normalized());
      out.null_scaled.push_back(ns);
      out.undetermined.push_back(DescribeCombination(ns, names));
    } else {
      const Eigen::VectorXd v = eig.eigenvectors().col(k).cwiseQuotient(col_scale);
      out.pseudo_inverse += v * v.transpose() / ev[k];
      ++out.rank;
      if (rel_sv < 1e-4) out.weak_singular_values.push_back(rel_sv);
    }
  }
  return out;
}

}  // namespace internal
}  // namespace eocal
