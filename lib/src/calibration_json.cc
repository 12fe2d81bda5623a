#include "eocal/calibration_json.h"

#include <Eigen/LU>
#include <cmath>

#include "eocal/atomic_file.h"
#include "eocal/csv_reader.h"

namespace eocal {
namespace {

using Json = nlohmann::ordered_json;

const char* const kSigmaKeys[kNumParameters] = {"roll_deg", "pitch_deg", "yaw_deg",         "tx",
                                                "ty",       "tz",        "pitch_offset_deg"};

Json EulerJson(const EulerXyzDeg& e) {
  return Json{{"roll", e.roll_deg}, {"pitch", e.pitch_deg}, {"yaw", e.yaw_deg}};
}

// Finite doubles only: JSON has no NaN.
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

}  // namespace

Json CalibrationRecordToJson(const CalibrationRecord& r) {
  const Calibration& c = r.calibration;
  Json j;
  j["format"] = "eocal-calibration-1";
  j["method"] = r.method;
  j["azimuth_convention"] = AzimuthConventionName(c.convention);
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
  Json it = Json::array();
  for (const PaperFlowPass& p : r.iterations) {
    it.push_back(Json{{"rms_az_deg", Number(p.rms_az_deg)},
                      {"rms_el_deg", Number(p.rms_el_deg)},
                      {"mean_pitch_diff_deg", Number(p.mean_pitch_diff_deg)},
                      {"offset_deg", Number(p.offset_deg)}});
  }
  j["iterations"] = it;
  if (r.has_sigma) {
    Json s = Json::object();
    Json reasons = Json::object();
    for (int k = 0; k < kNumParameters; ++k) {
      s[kSigmaKeys[k]] = r.sigma[k].value ? Number(*r.sigma[k].value) : Json(nullptr);
      if (!r.sigma[k].value) reasons[kSigmaKeys[k]] = r.sigma[k].reason;
    }
    j["sigma"] = s;
    if (!reasons.empty()) j["sigma_null_reasons"] = reasons;
  }
  if (r.covariance) {
    Json cov = Json::array();
    for (int a = 0; a < kNumParameters; ++a) {
      Json row = Json::array();
      for (int b = 0; b < kNumParameters; ++b) row.push_back(Number((*r.covariance)(a, b)));
      cov.push_back(row);
    }
    j["covariance"] =
        Json{{"order", {"roll_deg", "pitch_deg", "yaw_deg", "tx", "ty", "tz", "pitch_offset_deg"}},
             {"matrix", cov}};
  }
  Json res = Json::array();
  for (const ObservationResidual& o : r.residuals) {
    res.push_back(Json{{"id", o.id},
                       {"az_deg", Number(o.az_deg)},
                       {"el_deg", Number(o.el_deg)},
                       {"range", Number(o.range)},
                       {"outlier", o.outlier}});
  }
  j["residuals"] = res;
  if ((c.terms.Any() || c.range_terms.Any()) && !r.extra.contains("terms")) {
    Json terms = Json::object();
    for (int k = 0; k < kNumAxisTerms; ++k)
      terms[AxisTermName(k)] = Json{{"value_arcsec", c.terms.arcsec[k]}, {"sigma_arcsec", nullptr}};
    terms["RC"] = Json{{"value_m", c.range_terms.constant_m}, {"sigma_m", nullptr}};
    terms["RS"] = Json{{"value_ppm", c.range_terms.scale_ppm}, {"sigma_ppm", nullptr}};
    j["terms"] = terms;
  }
  for (auto& [key, value] : r.extra.items()) j[key] = value;
  return j;
}

namespace {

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

}  // namespace

CalibrationRecord CalibrationRecordFromJson(const Json& j, const std::string& source) {
  if (!j.is_object()) Bad(source, "the document is not a JSON object");
  CalibrationRecord r;
  const Json& format = Get(j, "format", source);
  if (!format.is_string() || format.get<std::string>() != "eocal-calibration-1")
    Bad(source, "'format' is not \"eocal-calibration-1\"");
  if (auto it = j.find("method"); it != j.end() && it->is_string())
    r.method = it->get<std::string>();
  const Json& conv = Get(j, "azimuth_convention", source);
  if (!conv.is_string() ||
      !ParseAzimuthConvention(conv.get<std::string>(), &r.calibration.convention))
    Bad(source, "'azimuth_convention' must be \"north_cw\" or \"x_ccw\"");
  const Json& rows = Get(j, "rotation_matrix", source);
  if (!rows.is_array() || rows.size() != 3)
    Bad(source, "'rotation_matrix' must be 3 rows of 3 numbers");
  for (int a = 0; a < 3; ++a) {
    if (!rows[a].is_array() || rows[a].size() != 3)
      Bad(source, "'rotation_matrix' must be 3 rows of 3 numbers");
    for (int b = 0; b < 3; ++b)
      r.calibration.local_from_gimbal(a, b) = ElementNumber(
          rows[a][b], "rotation_matrix[" + std::to_string(a) + "][" + std::to_string(b) + "]",
          source);
  }
  const Eigen::Matrix3d& rot = r.calibration.local_from_gimbal;
  if (!rot.allFinite() || (rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      rot.determinant() < 0.0)
    Bad(source, "'rotation_matrix' is not a rotation (orthonormal with determinant +1)");
  // Remove the rounding of a printed matrix.
  r.calibration.local_from_gimbal = NearestRotation(rot);
  const Json& t = Get(j, "translation", source);
  if (!t.is_array() || t.size() != 3) Bad(source, "'translation' must be 3 numbers");
  for (int a = 0; a < 3; ++a)
    r.calibration.translation_in_gimbal[a] =
        ElementNumber(t[a], "translation[" + std::to_string(a) + "]", source);
  if (!r.calibration.translation_in_gimbal.allFinite()) Bad(source, "'translation' is not finite");
  r.calibration.pitch_offset_deg = GetNumber(j, "pitch_offset_deg", source);
  if (auto it = j.find("num_observations"); it != j.end() && it->is_number_integer())
    r.num_observations = it->get<int>();
  if (auto it = j.find("rms_az_deg"); it != j.end() && it->is_number())
    r.rms_az_deg = it->get<double>();
  if (auto it = j.find("rms_el_deg"); it != j.end() && it->is_number())
    r.rms_el_deg = it->get<double>();
  if (auto it = j.find("sigma"); it != j.end() && it->is_object()) {
    r.has_sigma = true;
    for (int k = 0; k < kNumParameters; ++k) {
      auto s = it->find(kSigmaKeys[k]);
      if (s != it->end() && s->is_number()) r.sigma[k].value = s->get<double>();
    }
  }
  if (auto it = j.find("terms"); it != j.end() && it->is_object()) {
    for (int k = 0; k < kNumAxisTerms; ++k) {
      auto t = it->find(AxisTermName(k));
      if (t == it->end()) continue;
      if (!t->is_object())
        Bad(source, std::string("'terms.") + AxisTermName(k) + "' is not an object");
      r.calibration.terms.arcsec[k] = GetNumber(*t, "value_arcsec", source);
    }
    if (auto rc = it->find("RC"); rc != it->end() && rc->is_object())
      r.calibration.range_terms.constant_m = GetNumber(*rc, "value_m", source);
    if (auto rs = it->find("RS"); rs != it->end() && rs->is_object())
      r.calibration.range_terms.scale_ppm = GetNumber(*rs, "value_ppm", source);
    if (r.calibration.terms.Any() && r.calibration.convention != AzimuthConvention::kNorthClockwise)
      Bad(source, "axis terms need the north_cw azimuth convention");
  }
  if (auto it = j.find("covariance"); it != j.end() && it->is_object()) {
    const Json& m = Get(*it, "matrix", source);
    if (!m.is_array() || m.size() != kNumParameters) Bad(source, "'covariance.matrix' must be 7x7");
    Eigen::Matrix<double, kNumParameters, kNumParameters> cov;
    for (int a = 0; a < kNumParameters; ++a) {
      if (!m[a].is_array() || m[a].size() != kNumParameters)
        Bad(source, "'covariance.matrix' must be 7x7");
      for (int b = 0; b < kNumParameters; ++b) {
        // null marks an undetermined entry: no usable covariance.
        cov(a, b) = m[a][b].is_number() ? m[a][b].get<double>() : std::nan("");
      }
    }
    r.covariance = cov;
  }
  return r;
}

void WriteCalibrationJson(const std::string& path, const CalibrationRecord& record) {
  WriteFileAtomically(path, CalibrationRecordToJson(record).dump(2) + "\n");
}

CalibrationRecord ParseCalibrationJson(const std::string& text, const std::string& source) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based byte position of the error; turn it into line and column.
    int line = 1, column = 1;
    const size_t end = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    for (size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = e.what();
    const size_t colon = what.find("syntax error");
    if (colon != std::string::npos) what = what.substr(colon);
    throw Error(SourceLocation{source, line, column}, "invalid JSON: " + what,
                "give a calibration file written by `eocal calibrate`");
  } catch (const nlohmann::json::exception& e) {
    // E.g. out_of_range.406, a number too large for a double: no position is reported.
    throw Error(SourceLocation{source, 0, 0}, std::string("invalid JSON: ") + e.what(),
                "give a calibration file written by `eocal calibrate`");
  }
  try {
    return CalibrationRecordFromJson(j, source);
  } catch (const nlohmann::json::exception& e) {
    throw Error(SourceLocation{source, 0, 0}, std::string("invalid calibration JSON: ") + e.what(),
                "give a calibration file written by `eocal calibrate`");
  }
}

CalibrationRecord ReadCalibrationJson(const std::string& path) {
  return ParseCalibrationJson(ReadFileToString(path), path);
}

}  // namespace eocal
