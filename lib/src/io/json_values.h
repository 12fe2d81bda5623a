// Internal: the JSON shapes every document eocal writes shares (calibration_json.cc,
// network_csv.cc): numbers (null for NaN: JSON has none), matrices as rows, the global test.
#ifndef EOCAL_SRC_IO_JSON_VALUES_H_
#define EOCAL_SRC_IO_JSON_VALUES_H_

#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>

#include "eocal/statistics.h"

namespace eocal {
namespace internal {

using Json = nlohmann::ordered_json;

// Finite doubles only: JSON has no NaN.
inline Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// Rows of numbers (null for NaN) of any matrix.
inline Json MatrixJson(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (int a = 0; a < m.rows(); ++a) {
    Json row = Json::array();
    for (int b = 0; b < m.cols(); ++b) row.push_back(Number(m(a, b)));
    rows.push_back(row);
  }
  return rows;
}

// The "global_test" object.
inline Json GlobalTestJson(const GlobalTest& t) {
  return Json{{"alpha", t.alpha},
              {"statistic", Number(t.statistic)},
              {"lower", Number(t.lower)},
              {"upper", Number(t.upper)},
              {"accepted", t.accepted}};
}

// The "w_test" object's critical value: Baarda's test at its family-wise alpha over its tests.
inline Json WTestCriticalJson(const WTestCritical& w) {
  return Json{{"alpha", w.alpha},
              {"num_tests", w.num_tests},
              {"alpha_single", Number(w.alpha_single)},
              {"critical_value", Number(w.critical_value)},
              {"power", w.power},
              {"delta0", Number(w.delta0)}};
}

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_IO_JSON_VALUES_H_
