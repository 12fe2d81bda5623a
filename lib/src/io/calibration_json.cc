#include "eocal/calibration_json.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <type_traits>

#include "base/ordered_chunks.h"
#include "eocal/calibrate_options.h"
#include "eocal/compare.h"
#include "eocal/csv_reader.h"
#include "eocal/output_files.h"
#include "eocal/version.h"
#include "io/csv_lexer.h"
#include "io/file_text.h"
#include "io/json_values.h"

namespace eocal {
namespace {

using internal::GlobalTestJson;
using internal::Json;
using internal::MatrixJson;
using internal::Number;

Json EulerJson(const EulerXyzDeg& e) {
  return Json{{"roll", e.roll_deg}, {"pitch", e.pitch_deg}, {"yaw", e.yaw_deg}};
}

// The "terms" object: one entry per fitted term, value and sigma keys with the term's unit.
Json TermsJson(const std::vector<TermEstimate>& terms) {
  Json j = Json::object();
  for (const TermEstimate& t : terms) {
    const std::string unit = InfoOfTerm(t.term).json_key;
    Json e;
    e["value_" + unit] = Number(t.value);
    e["sigma_" + unit] = t.sigma.value ? Number(*t.sigma.value) : Json(nullptr);
    if (!t.sigma.value && !t.sigma.reason.empty()) e["sigma_null_reason"] = t.sigma.reason;
    if (t.t_statistic()) e["t_statistic"] = Number(*t.t_statistic());
    j[t.name()] = e;
  }
  return j;
}

Json IdentifiabilityJson(const IdentifiabilityRecord& id) {
  Json j;
  j["determined"] = id.determined;
  j["rank"] = id.rank;
  j["num_free_parameters"] = id.num_free_parameters;
  j["undetermined"] = id.undetermined;
  j["not_determined_in_practice"] = id.not_determined_in_practice;
  return j;
}

// The 7 parameters' values keyed by their sigma keys (roll_deg, ..., tx, ..., pitch_offset_deg).
Json ParameterEffectJson(const std::array<double, kNumParameters>& v) {
  Json j = Json::object();
  for (int k = 0; k < kNumParameters; ++k) j[InfoOfParameter(k).json_key] = Number(v[k]);
  return j;
}

Json RefinementJson(const RefinementRecord& r) {
  const RefineSummary& f = r.summary;
  Json j;
  j["loss"] = r.loss;
  j["sigma_arcsec"] = r.sigma_arcsec;
  j["sigma_range"] = r.sigma_range;
  j["converged"] = f.converged;
  j["termination"] = f.termination;
  j["initial_guess"] = f.initial_guess;
  j["initial_cost"] = Number(f.initial_cost);
  j["final_cost"] = Number(f.final_cost);
  j["iterations"] = f.num_iterations;
  j["num_residuals"] = f.num_residuals;
  j["redundancy"] = f.redundancy;
  j["variance_factor"] = Number(f.variance_factor);
  j["global_test"] = GlobalTestJson(f.global_test);
  if (f.w_tested) {
    Json w = internal::WTestCriticalJson(f.w_test);
    w["num_beyond_critical"] = f.num_beyond_critical;
    w["num_rejected"] = f.num_rejected;
    w["min_redundancy"] = Number(f.min_redundancy);
    w["max_mdb_arcsec"] = Number(f.max_mdb_arcsec);
    w["max_bnr"] = Number(f.max_bnr);
    w["max_parameter_effect"] = ParameterEffectJson(f.max_parameter_effect);
    j["w_test"] = w;
  }
  j["num_outliers"] = f.num_outliers;
  j["num_outliers_kept"] = f.num_outliers_kept;
  j["outlier_threshold"] = Number(f.outlier_threshold);
  j["num_masked"] = f.num_masked;
  j["seconds"] = f.seconds;
  j["iteration_costs"] = f.iteration_costs;
  j["warnings"] = f.warnings;
  Json corr = Json::array();
  for (const RefineSummary::Correlation& c : f.strong_correlations)
    corr.push_back(Json{
        {"a", ParameterName(c.a)}, {"b", ParameterName(c.b)}, {"correlation", Number(c.value)}});
  j["strong_correlations"] = corr;
  j["population_sd_arcsec"] =
      std::isfinite(f.population_sd_arcsec) ? Number(f.population_sd_arcsec) : Json();
  Json phases = Json::object();
  for (const auto& [name, seconds] : f.phase_seconds) phases[name] = seconds;
  j["phase_seconds"] = phases;
  return j;
}

Json ParametersJson(const CalibrationRecord& r) {
  const Calibration& c = r.calibration;
  Json j;
  j["format"] = "eocal-calibration-1";
  j["eocal_version"] = kVersion;
  j["method"] = r.method;
  j["usable"] = r.usable;
  j["unusable_reasons"] = r.unusable_reasons;
  if (std::isfinite(r.predicted_pointing_arcsec))
    j["predicted_pointing"] =
        Json{{"rms_arcsec", r.predicted_pointing_arcsec}, {"source", r.predicted_pointing_source}};
  j["azimuth_convention"] = AzimuthConventionName(c.convention);
  j["length_unit"] = r.length_unit;
  Json rows = Json::array();
  for (int i = 0; i < 3; ++i)
    rows.push_back(
        Json{c.local_from_gimbal(i, 0), c.local_from_gimbal(i, 1), c.local_from_gimbal(i, 2)});
  j["rotation_matrix"] = rows;
  j["euler_xyz_deg"] = EulerJson(c.Euler());
  j["inverse_euler_xyz_deg"] = EulerJson(c.InverseEuler());
  j["translation"] =
      Json{c.translation_in_gimbal.x(), c.translation_in_gimbal.y(), c.translation_in_gimbal.z()};
  j["pitch_offset_deg"] = c.pitch_offset_deg;
  j["num_observations"] = r.num_observations;
  j["rms_az_deg"] = Number(r.rms_az_deg);
  j["rms_el_deg"] = Number(r.rms_el_deg);
  j["sky_rms_arcsec"] = Number(r.sky_rms_arcsec);
  return j;
}

Json UncertaintyJson(const CalibrationRecord& r, Json j) {
  if (r.has_sigma) {
    Json s = Json::object();
    Json reasons = Json::object();
    for (int k = 0; k < kNumParameters; ++k) {
      const char* key = InfoOfParameter(k).json_key;
      s[key] = r.sigma[k].value ? Number(*r.sigma[k].value) : Json(nullptr);
      if (!r.sigma[k].value) reasons[key] = r.sigma[k].reason;
    }
    j["sigma"] = s;
    if (!reasons.empty()) j["sigma_null_reasons"] = reasons;
  }
  if (r.covariance) {
    Json order = Json::array();
    for (int k = 0; k < kNumParameters; ++k) order.push_back(InfoOfParameter(k).json_key);
    j["covariance"] = Json{{"order", order}, {"matrix", MatrixJson(*r.covariance)}};
  }
  // With terms: every fitted quantity's covariance, each in its unit (docs/formats.md).
  if (r.full_covariance && r.full_covariance->rows() > kNumParameters) {
    j["covariance_with_terms"] =
        Json{{"order", r.full_covariance_names}, {"matrix", MatrixJson(*r.full_covariance)}};
  }
  return j;
}

// The run's options, each value in its JSON type (calibrate_options.h's kinds).
Json OptionsJson(const std::vector<std::pair<std::string, std::string>>& options) {
  Json j = Json::object();
  for (const auto& [name, value] : options) {
    const CalibrateOption* o = FindCalibrateOption(name);
    const OptionKind kind = o ? o->kind : OptionKind::kText;
    if (kind == OptionKind::kBool)
      j[name] = value == "true";
    else if (kind == OptionKind::kInteger)
      j[name] = std::stoll(value);
    else if (kind == OptionKind::kNumber)
      j[name] = Number(std::stod(value));
    else
      j[name] = value;
  }
  return j;
}

Json CalibrationRecordToJson(const CalibrationRecord& r) {
  Json j = ParametersJson(r);
  Json it = Json::array();
  for (const PaperFlowPass& p : r.iterations) {
    it.push_back(Json{{"rms_az_deg", Number(p.rms_az_deg)},
                      {"rms_el_deg", Number(p.rms_el_deg)},
                      {"mean_pitch_diff_deg", Number(p.mean_pitch_diff_deg)},
                      {"offset_deg", Number(p.offset_deg)}});
  }
  j["iterations"] = it;
  j = UncertaintyJson(r, std::move(j));
  // The residuals are streamed in its place by StreamCalibrationJson().
  j["residuals"] = Json::array();
  const Calibration& c = r.calibration;
  if (!r.terms.empty()) {
    j["terms"] = TermsJson(r.terms);
  } else if (HasAnyTerm(c)) {
    j["terms"] = TermsJson(TermsOfCalibration(c));
  }
  if (r.paper_flow) {
    j["converged"] = r.paper_flow->converged;
    j["message"] = r.paper_flow->message;
    j["diverged"] = r.paper_flow->diverged;
  }
  if (r.term_selection) {
    const TermSelection& ts = *r.term_selection;
    Json path = Json::array();
    for (const TermSelectionStep& step : ts.path)
      path.push_back(Json{{"action", TermSelectionActionName(step.action)},
                          {"term", step.term >= 0 ? Json(TermName(step.term)) : Json()},
                          {"bic", Number(step.bic)},
                          {"abs_t", Number(step.t)},
                          {"sky_rms_arcsec", Number(step.sky_rms_arcsec)},
                          {"reason", step.reason}});
    j["term_selection"] = Json{{"candidates", SelectedTermsText(ts.candidates)},
                               {"selected", SelectedTermsText(ts.selected)},
                               {"num_observations", ts.num_observations},
                               {"path", path}};
  }
  if (r.cross_validation) {
    const CrossValidationResult& cv = *r.cross_validation;
    auto errors = [](const PredictionErrors& e) {
      return Json{{"rms_arcsec", Number(e.rms_arcsec)}, {"p95_arcsec", Number(e.p95_arcsec)}};
    };
    j["cross_validation"] =
        Json{{"folds", cv.folds},
             {"num_groups", cv.num_groups},
             {"num_predicted", cv.num_predicted},
             {"failed_folds", cv.failed_folds},
             {"azimuth", errors(cv.azimuth)},
             {"elevation", errors(cv.elevation)},
             {"total", errors(cv.total)},
             {"fit", Json{{"azimuth", errors(cv.fit_azimuth)},
                          {"elevation", errors(cv.fit_elevation)},
                          {"total", errors(cv.fit_total)}}},
             {"predicted_from_covariance",
              Json{{"azimuth_rms_arcsec", Number(cv.predicted_azimuth_arcsec)},
                   {"elevation_rms_arcsec", Number(cv.predicted_elevation_arcsec)}}}};
  }
  if (r.refinement) {
    j["identifiability"] = IdentifiabilityJson(r.refinement->identifiability());
    j["refinement"] = RefinementJson(*r.refinement);
    j["correlation"] = MatrixJson(r.refinement->correlation);
  }
  if (r.input) {
    Json read = Json::object();
    for (const auto& [name, value] : r.input->read_options) read[name] = value;
    j["input"] = Json{{"path", r.input->path},
                      {"size", r.input->size},
                      {"fnv1a64", r.input->fnv1a64},
                      {"read_options", read}};
  }
  if (!r.options.empty()) j["options"] = OptionsJson(r.options);
  return j;
}

[[noreturn]] void Bad(const std::string& source, const std::string& what) {
  throw Error(SourceLocation{source, 0, 0}, "invalid calibration JSON: " + what,
              "give a file written by `eocal calibrate` (format eocal-calibration-1)");
}

const Json& Get(const Json& j, const char* key, const std::string& source) {
  auto it = j.find(key);
  if (it == j.end()) Bad(source, std::string("missing key '") + key + "'");
  return *it;
}

double GetNumber(const Json& j, const char* key, const std::string& source) {
  const Json& v = Get(j, key, source);
  if (!v.is_number()) Bad(source, std::string("key '") + key + "' is not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) Bad(source, std::string("key '") + key + "' is not finite");
  return d;
}

double ElementNumber(const Json& v, const std::string& what, const std::string& source) {
  if (!v.is_number()) Bad(source, what + " is not a number");
  return v.get<double>();
}

void CheckPlausible(const ParameterInfo& info, double value, const std::string& key,
                    const std::string& source) {
  if (IsPlausibleValue(info, value)) return;
  char buf[200];
  std::snprintf(buf, sizeof(buf), "'%s' = %.6g %s is implausible (|%s| <= %g %s)", key.c_str(),
                value, info.unit, info.name, info.max_abs, info.unit);
  Bad(source, buf);
}

// A covariance must be symmetric and positive semi-definite on its determined (finite) rows.
void CheckCovariance(const ParameterMatrix& cov, const std::string& source) {
  std::vector<int> rows;
  for (int a = 0; a < kNumParameters; ++a)
    if (cov.row(a).allFinite()) rows.push_back(a);
  const int n = static_cast<int>(rows.size());
  Eigen::MatrixXd m(n, n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) m(a, b) = cov(rows[a], rows[b]);
  if (n == 0) return;
  const double scale = m.cwiseAbs().maxCoeff();
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    Bad(source, "'covariance.matrix' is not symmetric");
  // Scale-free test: the correlation matrix D^-1/2 C D^-1/2 has eigenvalues >= 0.
  for (int a = 0; a < n; ++a) {
    if (!(m(a, a) >= 0.0)) Bad(source, "'covariance.matrix' has a negative variance");
    const ParameterInfo& info = InfoOfParameter(rows[a]);
    if (m(a, a) > info.max_abs * info.max_abs)
      Bad(source, "/covariance/matrix/" + std::to_string(rows[a]) + "/" + std::to_string(rows[a]) +
                      ": the variance of " + info.json_key +
                      " is beyond its bound (a sigma above " + FormatTermNumber(info.max_abs) +
                      ")");
  }
  Eigen::VectorXd d = m.diagonal().cwiseSqrt();
  for (int a = 0; a < n; ++a) d[a] = d[a] > 0.0 ? 1.0 / d[a] : 0.0;
  const Eigen::MatrixXd corr = d.asDiagonal() * m * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(corr, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues().minCoeff() < -1e-6)
    Bad(source, "'covariance.matrix' is not positive semi-definite");
}

// Optional keys: read when present with the right type.
template <typename T>
void ReadOptional(const Json& j, const char* key, T* out) {
  auto it = j.find(key);
  if (it == j.end()) return;
  if constexpr (std::is_same_v<T, std::string>) {
    if (it->is_string()) *out = it->get<std::string>();
  } else if constexpr (std::is_same_v<T, int>) {
    if (it->is_number_integer()) *out = it->get<int>();
  } else {
    if (it->is_number()) *out = it->get<double>();
  }
}

Eigen::Matrix3d ReadRotation(const Json& j, const std::string& source) {
  const Json& rows = Get(j, "rotation_matrix", source);
  if (!rows.is_array() || rows.size() != 3)
    Bad(source, "'rotation_matrix' must be 3 rows of 3 numbers");
  Eigen::Matrix3d rot;
  for (int a = 0; a < 3; ++a) {
    if (!rows[a].is_array() || rows[a].size() != 3)
      Bad(source, "'rotation_matrix' must be 3 rows of 3 numbers");
    for (int b = 0; b < 3; ++b)
      rot(a, b) = ElementNumber(
          rows[a][b], "rotation_matrix[" + std::to_string(a) + "][" + std::to_string(b) + "]",
          source);
  }
  if (!rot.allFinite() || (rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      rot.determinant() < 0.0)
    Bad(source, "'rotation_matrix' is not a rotation (orthonormal with determinant +1)");
  return NearestRotation(rot);  // removes the rounding of a printed matrix
}

// The Euler angles, when the file has them, say what the matrix says (a hand-edited angle would
// otherwise be ignored): the matrices of the two agree to 1e-9.
void CheckEulerAgrees(const Json& j, const Eigen::Matrix3d& rotation, const std::string& source) {
  auto it = j.find("euler_xyz_deg");
  if (it == j.end()) return;
  if (!it->is_object()) Bad(source, "/euler_xyz_deg is not an object of roll, pitch and yaw");
  EulerXyzDeg e;
  e.roll_deg = GetNumber(*it, "roll", source);
  e.pitch_deg = GetNumber(*it, "pitch", source);
  e.yaw_deg = GetNumber(*it, "yaw", source);
  if ((RotationFromEulerXyz(e) - rotation).cwiseAbs().maxCoeff() > 1e-9) {
    const EulerXyzDeg m = EulerXyzFromRotation(rotation);
    char buf[320];
    std::snprintf(buf, sizeof(buf),
                  "/euler_xyz_deg (roll %.9g, pitch %.9g, yaw %.9g deg) disagrees with "
                  "/rotation_matrix (roll %.9g, pitch %.9g, yaw %.9g deg)",
                  e.roll_deg, e.pitch_deg, e.yaw_deg, m.roll_deg, m.pitch_deg, m.yaw_deg);
    throw Error(SourceLocation{source, 0, 0}, std::string("invalid calibration JSON: ") + buf,
                "the rotation is read from rotation_matrix: edit both, or delete euler_xyz_deg");
  }
}

void ReadParameters(const Json& j, const std::string& source, CalibrationRecord* r) {
  const Json& format = Get(j, "format", source);
  if (!format.is_string() || format.get<std::string>() != "eocal-calibration-1")
    Bad(source, "'format' is not \"eocal-calibration-1\"");
  ReadOptional(j, "eocal_version", &r->eocal_version);
  ReadOptional(j, "method", &r->method);
  const Json& conv = Get(j, "azimuth_convention", source);
  if (!conv.is_string() ||
      !ParseAzimuthConvention(conv.get<std::string>(), &r->calibration.convention))
    Bad(source, "'azimuth_convention' must be \"north_cw\" or \"x_ccw\"");
  r->calibration.local_from_gimbal = ReadRotation(j, source);
  CheckEulerAgrees(j, r->calibration.local_from_gimbal, source);
  const Json& t = Get(j, "translation", source);
  if (!t.is_array() || t.size() != 3) Bad(source, "'translation' must be 3 numbers");
  for (int a = 0; a < 3; ++a)
    r->calibration.translation_in_gimbal[a] =
        ElementNumber(t[a], "translation[" + std::to_string(a) + "]", source);
  if (!r->calibration.translation_in_gimbal.allFinite()) Bad(source, "'translation' is not finite");
  for (int a = 0; a < 3; ++a)
    CheckPlausible(InfoOfParameter(kTx + a), r->calibration.translation_in_gimbal[a],
                   "translation[" + std::to_string(a) + "]", source);
  r->calibration.pitch_offset_deg = GetNumber(j, "pitch_offset_deg", source);
  CheckPlausible(InfoOfParameter(kPitchOffset), r->calibration.pitch_offset_deg, "pitch_offset_deg",
                 source);
  ReadOptional(j, "num_observations", &r->num_observations);
  ReadOptional(j, "length_unit", &r->length_unit);
  ReadOptional(j, "rms_az_deg", &r->rms_az_deg);
  ReadOptional(j, "rms_el_deg", &r->rms_el_deg);
  ReadOptional(j, "sky_rms_arcsec", &r->sky_rms_arcsec);
}

// The covariance's "order" is the 7 parameters' sigma keys, in ParameterIndex order.
void CheckCovarianceOrder(const Json& covariance, const std::string& source) {
  auto order = covariance.find("order");
  if (order == covariance.end()) return;
  std::string expected;
  for (int k = 0; k < kNumParameters; ++k)
    expected += std::string(k ? ", " : "") + InfoOfParameter(k).json_key;
  bool ok = order->is_array() && order->size() == kNumParameters;
  for (int k = 0; ok && k < kNumParameters; ++k)
    ok = (*order)[k].is_string() && (*order)[k].get<std::string>() == InfoOfParameter(k).json_key;
  if (!ok)
    Bad(source, "/covariance/order must be [" + expected + "] (the matrix is in that order)");
}

// "covariance_with_terms": an order of the 7 parameters then terms, and a square matrix.
void ReadFullCovariance(const Json& j, const std::string& source, CalibrationRecord* r) {
  auto it = j.find("covariance_with_terms");
  if (it == j.end() || it->is_null()) return;
  const std::string where = "/covariance_with_terms";
  if (!it->is_object()) Bad(source, where + " must be an object of order and matrix");
  const Json& order = Get(*it, "order", source);
  const Json& m = Get(*it, "matrix", source);
  if (!order.is_array() || order.size() < kNumParameters || !m.is_array() ||
      m.size() != order.size())
    Bad(source, where +
                    ": 'order' must name the 7 parameters and the terms, and 'matrix' be "
                    "square of that size");
  const int n = static_cast<int>(order.size());
  std::vector<std::string> names;
  for (int a = 0; a < n; ++a) {
    const bool known = order[a].is_string() &&
                       (a < kNumParameters ? order[a].get<std::string>() == ParameterName(a)
                                           : FindTerm(order[a].get<std::string>()) >= 0);
    if (!known) Bad(source, where + "/order/" + std::to_string(a) + " is not the expected name");
    names.push_back(order[a].get<std::string>());
  }
  Eigen::MatrixXd cov(n, n);
  for (int a = 0; a < n; ++a) {
    if (!m[a].is_array() || static_cast<int>(m[a].size()) != n)
      Bad(source,
          where + "/matrix/" + std::to_string(a) + " must have " + std::to_string(n) + " numbers");
    for (int b = 0; b < n; ++b)
      cov(a, b) = m[a][b].is_number() ? m[a][b].get<double>() : std::nan("");
  }
  r->full_covariance = cov;
  r->full_covariance_names = names;
}

void ReadSigmas(const Json& j, const std::string& source, CalibrationRecord* r) {
  if (auto it = j.find("sigma"); it != j.end() && it->is_object()) {
    r->has_sigma = true;
    const auto reasons = j.find("sigma_null_reasons");
    for (int k = 0; k < kNumParameters; ++k) {
      const char* key = InfoOfParameter(k).json_key;
      if (auto s = it->find(key); s != it->end() && !s->is_null()) {
        if (!s->is_number() || !(s->get<double>() >= 0.0) ||
            !(s->get<double>() <= InfoOfParameter(k).max_abs))
          Bad(source, std::string("/sigma/") + key + " must be null or a number from 0 to " +
                          FormatTermNumber(InfoOfParameter(k).max_abs));
        r->sigma[k].value = s->get<double>();
      }
      if (reasons != j.end() && reasons->is_object())
        ReadOptional(*reasons, key, &r->sigma[k].reason);
    }
  }
  if (auto it = j.find("covariance"); it != j.end() && !it->is_null()) {
    if (!it->is_object()) Bad(source, "/covariance must be an object of order and matrix");
    CheckCovarianceOrder(*it, source);
    const Json& m = Get(*it, "matrix", source);
    if (!m.is_array() || m.size() != kNumParameters) Bad(source, "'covariance.matrix' must be 7x7");
    ParameterMatrix cov;
    for (int a = 0; a < kNumParameters; ++a) {
      if (!m[a].is_array() || m[a].size() != kNumParameters)
        Bad(source, "'covariance.matrix' must be 7x7");
      for (int b = 0; b < kNumParameters; ++b) {
        // null marks an undetermined entry: no usable covariance.
        cov(a, b) = m[a][b].is_number() ? m[a][b].get<double>() : std::nan("");
      }
    }
    CheckCovariance(cov, source);
    r->covariance = cov;
  }
  ReadFullCovariance(j, source, r);
}

void ReadTerms(const Json& j, const std::string& source, CalibrationRecord* r) {
  auto it = j.find("terms");
  if (it == j.end() || it->is_null()) return;
  if (!it->is_object()) Bad(source, "/terms must be an object of terms");
  std::vector<int> listed;  // the rigorous terms in Term order, then the first-order ones
  for (const auto& [name, value] : it->items()) {
    if (FindTerm(name) < 0 || TermName(FindTerm(name)) != name)
      Bad(source, "/terms/" + name + " is not a term eocal knows (" + TermNamesText() + ")");
    listed.push_back(FindTerm(name));
  }
  std::stable_sort(listed.begin(), listed.end(),
                   [](int a, int b) { return !IsFirstOrderTerm(a) && IsFirstOrderTerm(b); });
  for (int k : listed) {
    auto t = it->find(TermName(k));
    if (!t->is_object()) Bad(source, std::string("'terms.") + TermName(k) + "' is not an object");
    const std::string unit = InfoOfTerm(k).json_key;
    TermEstimate e;
    e.term = k;
    e.value = GetNumber(*t, ("value_" + unit).c_str(), source);
    CheckPlausible(InfoOfTerm(k), e.value, std::string("terms.") + TermName(k), source);
    if (auto s = t->find("sigma_" + unit); s != t->end() && s->is_number()) e.sigma.value = *s;
    ReadOptional(*t, "sigma_null_reason", &e.sigma.reason);
    r->calibration.SetTermValue(k, e.value);
    r->terms.push_back(e);
  }
  if ((r->calibration.terms.Any() || r->calibration.first_order.Any()) &&
      r->calibration.convention != AzimuthConvention::kNorthClockwise)
    Bad(source, "axis terms need the north_cw azimuth convention");
}

// What a reader needs of the refinement's account (its verdict and counts; the rest is for
// people), and the residuals: present keys of the right type are read, others ignored.
void ReadRefinementAndResiduals(const Json& j, CalibrationRecord* r) {
  if (auto f = j.find("refinement"); f != j.end() && f->is_object()) {
    RefinementRecord rr;
    RefineSummary& s = rr.summary;
    if (auto c = f->find("converged"); c != f->end() && c->is_boolean())
      s.converged = c->get<bool>();
    ReadOptional(*f, "loss", &rr.loss);
    ReadOptional(*f, "iterations", &s.num_iterations);
    ReadOptional(*f, "redundancy", &s.redundancy);
    ReadOptional(*f, "variance_factor", &s.variance_factor);
    ReadOptional(*f, "num_outliers", &s.num_outliers);
    ReadOptional(*f, "num_outliers_kept", &s.num_outliers_kept);
    ReadOptional(*f, "num_masked", &s.num_masked);
    if (auto id = j.find("identifiability"); id != j.end() && id->is_object()) {
      ReadOptional(*id, "rank", &s.rank);
      ReadOptional(*id, "num_free_parameters", &s.num_free_parameters);
      // "determined" false with no (or equal) counts: one free parameter more than the rank.
      if (auto d = id->find("determined"); d != id->end() && d->is_boolean())
        if (!d->get<bool>() && s.rank >= s.num_free_parameters) s.num_free_parameters = s.rank + 1;
    }
    r->refinement = rr;
  }
  auto res = j.find("residuals");
  if (res == j.end() || !res->is_array()) return;
  r->residuals.reserve(res->size());
  for (const Json& e : *res) {
    if (!e.is_object()) continue;
    ObservationResidual o;
    std::string id;
    ReadOptional(e, "id", &id);
    r->residual_ids.push_back(id);
    ReadOptional(e, "az_deg", &o.az_deg);
    ReadOptional(e, "el_deg", &o.el_deg);
    ReadOptional(e, "range", &o.range);
    if (auto b = e.find("outlier"); b != e.end() && b->is_boolean()) o.outlier = b->get<bool>();
    if (auto b = e.find("masked"); b != e.end() && b->is_boolean()) o.masked = b->get<bool>();
    ReadOptional(e, "w", &o.w);
    ReadOptional(e, "redundancy", &o.redundancy);
    ReadOptional(e, "mdb_arcsec", &o.mdb_arcsec);
    ReadOptional(e, "mdb_range", &o.mdb_range);
    ReadOptional(e, "bnr", &o.bnr);
    if (auto b = e.find("rejected"); b != e.end() && b->is_boolean()) o.rejected = b->get<bool>();
    r->residuals.push_back(std::move(o));
  }
}

// The options read back as text (the form SetCalibrateOption() takes).
void ReadOptions(const Json& j, const std::string& source, CalibrationRecord* r) {
  auto it = j.find("options");
  if (it == j.end()) return;
  if (!it->is_object()) Bad(source, "'options' is not an object");
  for (const auto& [name, value] : it->items()) {
    std::string text;
    if (value.is_boolean()) {
      text = value.get<bool>() ? "true" : "false";
    } else if (value.is_number_integer()) {
      text = std::to_string(value.get<long long>());
    } else if (value.is_number()) {
      text = CalibrateOptionNumberText(value.get<double>());  // as the option table writes it
    } else if (value.is_string()) {
      text = value.get<std::string>();
    } else {
      Bad(source, "option '" + name + "' is neither a bool, a number nor a string");
    }
    r->options.emplace_back(name, text);
  }
}

// The batch's "input" object (absent in other files).
void ReadInputIdentity(const Json& j, const std::string& source, CalibrationRecord* r) {
  auto it = j.find("input");
  if (it == j.end()) return;
  if (!it->is_object()) Bad(source, "'input' is not an object");
  CalibrationRecord::InputIdentity id;
  ReadOptional(*it, "path", &id.path);
  ReadOptional(*it, "fnv1a64", &id.fnv1a64);
  if (auto s = it->find("size"); s != it->end() && s->is_number_unsigned())
    id.size = s->get<uint64_t>();
  if (auto ro = it->find("read_options"); ro != it->end() && ro->is_object())
    for (const auto& [name, value] : ro->items())
      if (value.is_string()) id.read_options.emplace_back(name, value.get<std::string>());
  r->input = id;
}

// "usable" and "unusable_reasons"; without them (a file of eocal before 0.3, or written by
// hand), usable unless the file records that its method did not converge.
void ReadVerdict(const Json& j, const std::string& source, CalibrationRecord* r) {
  if (auto u = j.find("usable"); u != j.end()) {
    if (!u->is_boolean()) Bad(source, "'usable' must be true or false");
    r->usable = u->get<bool>();
    if (auto reasons = j.find("unusable_reasons"); reasons != j.end() && reasons->is_array())
      for (const Json& reason : *reasons)
        if (reason.is_string()) r->unusable_reasons.push_back(reason.get<std::string>());
    return;
  }
  bool recorded_not_converged = r->paper_flow && !r->paper_flow->converged;
  if (auto f = j.find("refinement"); f != j.end() && f->is_object())
    if (auto c = f->find("converged"); c != f->end() && c->is_boolean() && !c->get<bool>())
      recorded_not_converged = true;
  if (recorded_not_converged) {
    r->usable = false;
    r->unusable_reasons.push_back("not converged (the file records \"converged\": false)");
  }
}

CalibrationRecord CalibrationRecordFromJson(const Json& j, const std::string& source) {
  if (!j.is_object()) Bad(source, "the document is not a JSON object");
  CalibrationRecord r;
  ReadParameters(j, source, &r);
  ReadSigmas(j, source, &r);
  ReadTerms(j, source, &r);
  ReadRefinementAndResiduals(j, &r);
  ReadOptions(j, source, &r);
  ReadInputIdentity(j, source, &r);
  if (auto it = j.find("converged"); it != j.end() && it->is_boolean() && r.method == "paper") {
    r.paper_flow = PaperFlowRecord{it->get<bool>(), ""};
    ReadOptional(j, "message", &r.paper_flow->message);
  }
  ReadVerdict(j, source, &r);
  return r;
}

}  // namespace

std::string FormatComparisonJson(const std::vector<MethodComparison>& rows,
                                 const ObservationSet& set, bool with_truth) {
  Json j;
  j["format"] = "eocal-comparison-1";
  j["eocal_version"] = kVersion;
  j["observations"] = set.source_name;
  j["num_observations"] = set.size();
  j["azimuth_convention"] = AzimuthConventionName(set.convention);
  Json methods = Json::array();
  for (const MethodComparison& r : rows) {
    Json m;
    m["method"] = r.record.method;
    Json params = Json::object();
    const Eigen::Matrix<double, kNumParameters, 1> v = r.record.calibration.ParameterVector();
    for (int k = 0; k < kNumParameters; ++k) params[InfoOfParameter(k).json_key] = Number(v[k]);
    m["parameters"] = params;
    m = UncertaintyJson(r.record, std::move(m));
    if (!r.record.terms.empty()) m["terms"] = TermsJson(r.record.terms);
    m["rms_az_deg"] = Number(r.record.rms_az_deg);
    m["rms_el_deg"] = Number(r.record.rms_el_deg);
    m["sky_rms_arcsec"] = Number(r.record.sky_rms_arcsec);
    m["cost"] = Number(r.cost);
    m["seconds"] = r.summary.seconds;
    m["usable"] = r.summary.usable;
    m["unusable_reasons"] = r.record.unusable_reasons;
    m["summary"] = r.summary.brief;
    if (with_truth && r.error) {
      Json e = Json::object();
      for (int k = 0; k < kNumParameters; ++k)
        e[InfoOfParameter(k).json_key] = Number((*r.error)[k]);
      m["error_vs_truth"] = e;
    }
    methods.push_back(m);
  }
  j["methods"] = methods;
  return j.dump(2) + "\n";
}

namespace {

constexpr char kResidualsPlaceholder[] = "\"@eocal-residuals@\"";

// A string as nlohmann's dump() escapes it (ensure_ascii false).
void AppendString(std::string_view s, std::string* out) {
  *out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"':
        *out += "\\\"";
        break;
      case '\\':
        *out += "\\\\";
        break;
      case '\b':
        *out += "\\b";
        break;
      case '\f':
        *out += "\\f";
        break;
      case '\n':
        *out += "\\n";
        break;
      case '\r':
        *out += "\\r";
        break;
      case '\t':
        *out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          *out += buf;
        } else {
          *out += static_cast<char>(c);
        }
    }
  }
  *out += '"';
}

// Residuals formatted per chunk of the streamed outputs (about 200-350 KB of text).
constexpr size_t kResidualsPerChunk = 1000;

// Writers at a pointer into room reserved beforehand (no capacity check or call per piece: a
// residual is some twenty pieces).
template <size_t N>
char* Put(char* p, const char (&literal)[N]) {
  std::memcpy(p, literal, N - 1);
  return p + N - 1;
}

// A double as nlohmann's dump() writes it (its own shortest round-trip formatting), or null: at
// most kNumberBytes characters.
constexpr size_t kNumberBytes = 32;
char* PutNumber(char* p, double v) {
  if (!std::isfinite(v)) return Put(p, "null");
  return nlohmann::detail::to_chars(p, p + kNumberBytes, v);
}

// At most 2 + 6 * s.size() characters, as AppendString().
char* PutString(char* p, std::string_view s) {
  *p++ = '"';
  for (unsigned char c : s) {
    if (c >= 0x20 && c != '"' && c != '\\') {
      *p++ = static_cast<char>(c);
      continue;
    }
    std::string escaped;
    AppendString(std::string_view(reinterpret_cast<const char*>(&c), 1), &escaped);
    const size_t inner = escaped.size() - 2;  // without AppendString's quotes
    std::memcpy(p, escaped.data() + 1, inner);
    p += inner;
  }
  *p++ = '"';
  return p;
}

// One residual object inside the root's "residuals" array, as dump(2) indents it.
void AppendResidual(const ObservationResidual& o, std::string_view id, std::string* out) {
  // The literals (under 300 characters), 8 numbers and the id escaped at most.
  const size_t old = out->size();
  out->resize(old + 300 + 8 * kNumberBytes + 2 + 6 * id.size());
  char* p = out->data() + old;
  p = Put(p, "    {\n      \"id\": ");
  p = PutString(p, id);
  p = PutNumber(Put(p, ",\n      \"az_deg\": "), o.az_deg);
  p = PutNumber(Put(p, ",\n      \"el_deg\": "), o.el_deg);
  p = PutNumber(Put(p, ",\n      \"range\": "), o.range);
  p = o.outlier ? Put(p, ",\n      \"outlier\": true") : Put(p, ",\n      \"outlier\": false");
  if (o.masked) p = Put(p, ",\n      \"masked\": true");
  // The w-test and reliability, when the fit was tested and the observation was in it (or
  // rejected from it).
  if (std::isfinite(o.w)) {
    p = PutNumber(Put(p, ",\n      \"w\": "), o.w);
    p = PutNumber(Put(p, ",\n      \"redundancy\": "), o.redundancy);
    p = PutNumber(Put(p, ",\n      \"mdb_arcsec\": "), o.mdb_arcsec);
    if (std::isfinite(o.mdb_range)) p = PutNumber(Put(p, ",\n      \"mdb_range\": "), o.mdb_range);
    p = PutNumber(Put(p, ",\n      \"bnr\": "), o.bnr);
    if (o.rejected) p = Put(p, ",\n      \"rejected\": true");
  }
  p = Put(p, "\n    }");
  out->resize(p - out->data());
}

}  // namespace

void StreamCalibrationJson(const CalibrationRecord& record,
                           const std::function<void(std::string_view)>& sink, bool with_residuals,
                           int num_threads) {
  Json j = CalibrationRecordToJson(record);
  if (!with_residuals || record.residuals.empty()) {
    sink(j.dump(2) + "\n");
    return;
  }
  j["residuals"] = std::string(kResidualsPlaceholder).substr(1, sizeof(kResidualsPlaceholder) - 3);
  const std::string text = j.dump(2) + "\n";
  const size_t at = text.find(kResidualsPlaceholder);
  sink(std::string_view(text).substr(0, at));
  sink("[\n");
  const size_t n = record.residuals.size();
  internal::FormatChunksInOrder(
      n, kResidualsPerChunk, num_threads,
      [&](size_t begin, size_t end, std::string* chunk) {
        for (size_t i = begin; i < end; ++i) {
          AppendResidual(record.residuals[i], record.residual_id(i), chunk);
          *chunk += i + 1 < n ? ",\n" : "\n  ]";
        }
      },
      sink);
  sink(std::string_view(text).substr(at + sizeof(kResidualsPlaceholder) - 1));
}

void StreamResidualsCsv(const CalibrationRecord& record,
                        const std::function<void(std::string_view)>& sink, int num_threads) {
  const std::vector<ObservationResidual>& residuals = record.residuals;
  sink("id,az_deg,el_deg,range,outlier,masked\n");
  internal::FormatChunksInOrder(
      residuals.size(), kResidualsPerChunk, num_threads,
      [&](size_t begin, size_t end, std::string* chunk) {
        for (size_t i = begin; i < end; ++i) {
          const ObservationResidual& o = residuals[i];
          *chunk += internal::QuoteTextCell(record.residual_id(i));
          const size_t old = chunk->size();
          chunk->resize(old + 3 * (1 + kNumberBytes) + 16);  // the numbers and flags at most
          char* p = chunk->data() + old;
          for (double v : {o.az_deg, o.el_deg, o.range}) {
            *p++ = ',';
            if (std::isfinite(v)) p = PutNumber(p, v);  // empty when not finite
          }
          p = o.outlier ? Put(p, ",true") : Put(p, ",false");
          p = o.masked ? Put(p, ",true\n") : Put(p, ",false\n");
          chunk->resize(p - chunk->data());
        }
      },
      sink);
}

std::string FormatCalibrationJson(const CalibrationRecord& record) {
  std::string out;
  StreamCalibrationJson(record, [&](std::string_view piece) { out.append(piece); });
  return out;
}

void WriteCalibrationJson(const std::string& path, const CalibrationRecord& record) {
  WriteFileAtomically(path, FormatCalibrationJson(record));
}

// A parser callback that refuses a key given twice in one object (the JSON library would keep
// the last silently), naming it by its JSON pointer.
Json::parser_callback_t DuplicateKeyRefuser(const std::string& source) {
  struct Level {
    std::string name;  // of this value in its parent ("" for an array element or the root)
    std::vector<std::string> keys;  // few per object: a linear search is the fastest
  };
  auto levels = std::make_shared<std::vector<Level>>();
  auto pending = std::make_shared<std::string>();
  return [levels, pending, source](int, nlohmann::json::parse_event_t event, Json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start || event == E::array_start) {
      levels->push_back({*pending, {}});
      pending->clear();
    } else if (event == E::object_end || event == E::array_end) {
      if (!levels->empty()) levels->pop_back();
    } else if (event == E::key) {
      const std::string key = parsed.get<std::string>();
      std::vector<std::string>* keys = levels->empty() ? nullptr : &levels->back().keys;
      if (keys != nullptr && std::find(keys->begin(), keys->end(), key) != keys->end()) {
        std::string pointer;
        for (size_t k = 1; k < levels->size(); ++k)
          pointer += "/" + ((*levels)[k].name.empty() ? std::string("-") : (*levels)[k].name);
        throw Error(SourceLocation{source, 0, 0},
                    "invalid calibration JSON: the key " + pointer + "/" + key + " is given twice",
                    "keep one of them: which one was meant cannot be known");
      }
      if (keys != nullptr) keys->push_back(key);
      *pending = key;
    } else if (event == E::value) {
      pending->clear();
    }
    return true;
  };
}

// The line and column of byte `offset` of `text` (1-based).
SourceLocation LocationAt(std::string_view text, size_t offset, const std::string& source) {
  SourceLocation where{source, 1, 1};
  for (size_t i = 0; i < std::min(offset, text.size()); ++i)
    text[i] == '\n' ? (++where.line, where.column = 1) : ++where.column;
  return where;
}

// The first JSON pointer ("/covariance/order") in a message, or "".
std::string PointerIn(const std::string& message) {
  size_t at = message.find(" /");
  if (at == std::string::npos) at = message.rfind(": /");
  if (at == std::string::npos) return "";
  at = message.find('/', at);
  size_t end = at;
  while (end < message.size() && message[end] != ' ' && message[end] != ',' && message[end] != ':')
    ++end;
  return message.substr(at, end - at);
}

// Where the key a JSON pointer ends at stands in `text`: each named component found as "name":
// after the previous one (array indices are skipped), the position of the last. Line 0 when a
// component is not found.
SourceLocation LocateJsonPointer(std::string_view text, const std::string& pointer,
                                 const std::string& source) {
  SourceLocation where{source, 0, 0};
  size_t from = 0, found = std::string_view::npos;
  size_t start = 1;
  while (start <= pointer.size() && !pointer.empty()) {
    size_t slash = pointer.find('/', start);
    if (slash == std::string::npos) slash = pointer.size();
    const std::string name = pointer.substr(start, slash - start);
    start = slash + 1;
    if (name.empty() || name.find_first_not_of("0123456789") == std::string::npos) continue;
    const std::string quoted = "\"" + name + "\"";
    size_t at = text.find(quoted, from);
    while (at != std::string_view::npos) {
      size_t k = at + quoted.size();
      while (k < text.size() &&
             (text[k] == ' ' || text[k] == '\t' || text[k] == '\n' || text[k] == '\r'))
        ++k;
      if (k < text.size() && text[k] == ':') break;  // a key, not a string value
      at = text.find(quoted, at + 1);
    }
    if (at == std::string_view::npos) return where;
    found = at;
    from = at + quoted.size();
  }
  if (found == std::string_view::npos) return where;
  return LocationAt(text, found, source);
}

// `e` again with the line and column of the key its JSON pointer names, when found.
[[noreturn]] void RethrowAtItsKey(const Error& e, std::string_view text,
                                  const std::string& source) {
  const SourceLocation at = LocateJsonPointer(text, PointerIn(e.message()), source);
  if (at.line == 0) throw e;
  throw Error(at, e.message(), e.hint());
}

CalibrationRecord ParseCalibrationJson(const std::string& input, const std::string& source) {
  // A UTF-8 byte-order mark is accepted (as in the CSV readers).
  const std::string_view text = input.compare(0, 3, "\xEF\xBB\xBF") == 0
                                    ? std::string_view(input).substr(3)
                                    : std::string_view(input);
  Json j;
  try {
    j = Json::parse(text, DuplicateKeyRefuser(source));
  } catch (const Error& e) {  // a duplicate key: located at its first occurrence
    RethrowAtItsKey(e, text, source);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based byte position of the error.
    std::string what = e.what();
    const size_t colon = what.find("syntax error");
    if (colon != std::string::npos) what = what.substr(colon);
    throw Error(LocationAt(text, e.byte > 0 ? e.byte - 1 : 0, source), "invalid JSON: " + what,
                "give a calibration file written by `eocal calibrate`");
  } catch (const nlohmann::json::out_of_range& e) {
    // out_of_range.406, a number too large for a double: the library gives the number, not where
    // it is; found again in the text.
    const std::string what = e.what();
    const size_t open = what.find('\''), close = what.rfind('\'');
    const std::string number =
        open != std::string::npos && close > open ? what.substr(open + 1, close - open - 1) : "";
    const size_t at = number.empty() ? std::string_view::npos : text.find(number);
    throw Error(
        at != std::string_view::npos ? LocationAt(text, at, source) : SourceLocation{source, 0, 0},
        "invalid JSON: the number " + number + " is beyond the range of a double",
        "write a finite number (at most about 1.8e308 in magnitude)");
  } catch (const nlohmann::json::exception& e) {
    throw Error(SourceLocation{source, 0, 0}, std::string("invalid JSON: ") + e.what(),
                "give a calibration file written by `eocal calibrate`");
  }
  try {
    return CalibrationRecordFromJson(j, source);
  } catch (const Error& e) {
    // A semantic error names its key by a JSON pointer: give it the key's line and column too.
    if (e.where().line != 0) throw;
    RethrowAtItsKey(e, text, source);
  } catch (const nlohmann::json::exception& e) {
    throw Error(SourceLocation{source, 0, 0}, std::string("invalid calibration JSON: ") + e.what(),
                "give a calibration file written by `eocal calibrate`");
  }
}

CalibrationRecord ReadCalibrationJson(const std::string& path) {
  return ParseCalibrationJson(ReadFileToString(path), path);
}

void ReadInitialCalibration(CalibrateOptions* options) {
  if (options->initial_path.empty()) return;
  options->refine.initial_calibration = ReadCalibrationJson(options->initial_path).calibration;
}

}  // namespace eocal
