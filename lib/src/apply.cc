#include "eocal/apply.h"

#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "csv_lexer.h"

namespace eocal {
namespace {

bool Usable(const std::optional<ParameterCovariance>& c) { return c && c->allFinite(); }

// Calibration with parameter k moved by h (ParameterIndex units).
Calibration Perturbed(const Calibration& c, int k, double h) {
  Eigen::Matrix<double, kNumParameters, 1> v = c.ParameterVector();
  v[k] += h;
  return Calibration::FromParameters({v[kRoll], v[kPitch], v[kYaw]}, v.segment<3>(kTx),
                                     v[kPitchOffset], c.convention);
}

// First-order propagation: J C J^T with J by central differences (step 1e-6 in each unit).
template <typename Fn>
Eigen::Matrix3d Propagate(const Calibration& c, const ParameterCovariance& cov, Fn f) {
  Eigen::Matrix<double, 3, kNumParameters> j;
  const double h = 1e-6;
  for (int k = 0; k < kNumParameters; ++k)
    j.col(k) = (f(Perturbed(c, k, h)) - f(Perturbed(c, k, -h))) / (2 * h);
  return j * cov * j.transpose();
}

}  // namespace

LocatedTarget LocateTarget(const Calibration& c, const std::optional<ParameterCovariance>& cov,
                           const GimbalReading& reading) {
  LocatedTarget out;
  out.target_in_local = TargetInLocal(c, reading);
  if (Usable(cov)) {
    out.covariance =
        Propagate(c, *cov, [&](const Calibration& p) { return TargetInLocal(p, reading); });
  }
  return out;
}

GuidanceCommand PointAtTarget(const Calibration& c, const std::optional<ParameterCovariance>& cov,
                              const Eigen::Vector3d& target_in_local) {
  GuidanceCommand out;
  out.command = GimbalCommandForTarget(c, target_in_local);
  if (Usable(cov)) {
    const double az0 = out.command.az_deg;
    out.covariance = Propagate(c, *cov, [&](const Calibration& p) {
      const GimbalReading g = GimbalCommandForTarget(p, target_in_local);
      return Eigen::Vector3d(az0 + WrapDeg180(g.az_deg - az0), g.el_deg, g.range);
    });
  }
  return out;
}

namespace {

using internal::Field;

std::string Format(double v, int decimals) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::string ApplyCalibrationToCsv(const CalibrationRecord& record, std::string_view text,
                                  const std::string& source, const ApplyOptions& options,
                                  ApplySummary* summary) {
  internal::CsvLexer lexer(source);
  const Calibration& cal = record.calibration;
  std::optional<ParameterCovariance> cov = record.covariance;
  if (cov && !cov->allFinite()) cov.reset();
  std::optional<LocalGeodeticFrame> frame;
  if (options.station) frame.emplace(*options.station);
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);

  std::vector<Field> fields;
  std::unordered_map<std::string, int> column;
  std::vector<std::string> names;
  ApplyMode mode = options.mode;
  std::string out;
  int header_line = 0, rows = 0, line_no = 0;
  internal::LineReader lines(text);
  std::string_view line;
  enum class Target { kLocal, kGeodetic, kRefAzEl, kRefGeodetic } target = Target::kLocal;
  auto has = [&](const char* name) { return column.count(name) > 0; };
  while (lines.Next(&line, &line_no)) {
    if (line.size() > (1u << 16))
      lexer.Fail(line_no, (1 << 16) + 1, "line is longer than 65536 bytes",
                 "check that this is the input CSV");
    lexer.CheckBytes(line, line_no);
    const std::string_view trimmed = internal::Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    lexer.Split(line, line_no, &fields);
    if (header_line == 0) {
      header_line = line_no;
      for (size_t k = 0; k < fields.size(); ++k) {
        const std::string name(fields[k].text);
        if (name.empty()) lexer.Fail(line_no, fields[k].column, "empty column name in the header");
        if (!column.emplace(name, static_cast<int>(k)).second)
          lexer.Fail(line_no, fields[k].column,
                     "duplicated column '" + internal::Printable(name) + "'");
        names.push_back(name);
      }
      if (mode == ApplyMode::kAuto)
        mode = has("gimbal_az_deg") ? ApplyMode::kLocate : ApplyMode::kPoint;
      auto require = [&](std::initializer_list<const char*> cols, const char* hint) {
        for (const char* c : cols)
          if (!has(c))
            lexer.Fail(line_no, 1, std::string("missing required column '") + c + "'", hint);
      };
      if (mode == ApplyMode::kLocate) {
        require(
            {"gimbal_az_deg", "gimbal_el_deg", "gimbal_range_m"},
            "localisation needs gimbal_az_deg, gimbal_el_deg, gimbal_range_m (degrees, metres)");
        out += "id,east_m,north_m,up_m";
        if (frame) out += ",lat_deg,lon_deg,h_m";
        out += ",sigma_east_m,sigma_north_m,sigma_up_m\n";
      } else {
        const char* hint =
            "guidance needs target_east_m,target_north_m,target_up_m or target_lat_deg,"
            "target_lon_deg,target_h_m (with --station) or ref_az_deg,ref_el_deg,ref_range_m";
        if (has("target_east_m") || has("target_north_m") || has("target_up_m")) {
          target = Target::kLocal;
          require({"target_east_m", "target_north_m", "target_up_m"}, hint);
        } else if (has("target_lat_deg") || has("target_lon_deg") || has("target_h_m")) {
          target = Target::kGeodetic;
          require({"target_lat_deg", "target_lon_deg", "target_h_m"}, hint);
        } else if (has("ref_lat_deg")) {
          target = Target::kRefGeodetic;
          require({"ref_lat_deg", "ref_lon_deg", "ref_h_m"}, hint);
        } else {
          target = Target::kRefAzEl;
          require({"ref_az_deg", "ref_el_deg", "ref_range_m"}, hint);
        }
        if ((target == Target::kGeodetic || target == Target::kRefGeodetic) && !frame)
          lexer.Fail(line_no, 1, "WGS84 targets need the station",
                     "give --station=LAT,LON,H (degrees, degrees, ellipsoidal metres)");
        out +=
            "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,sigma_az_arcsec,sigma_el_arcsec,sigma_"
            "range_m\n";
      }
      continue;
    }
    if (fields.size() != names.size()) {
      const int col = fields.size() > names.size() ? fields[names.size()].column
                                                   : static_cast<int>(line.size()) + 1;
      lexer.Fail(line_no, col,
                 "expected " + std::to_string(names.size()) + " fields (as in the header on line " +
                     std::to_string(header_line) + "), found " + std::to_string(fields.size()),
                 "every line needs one value per header column");
    }
    auto number = [&](const char* name, double lo, double hi) {
      const Field& f = fields[column.at(name)];
      if (f.text.empty())
        lexer.Fail(line_no, f.column, std::string("column '") + name + "' is empty",
                   "this value is required");
      const double v = lexer.Number(f, line_no, name);
      if (v < lo || v > hi) {
        char buf[160];
        std::snprintf(buf, sizeof(buf), "column '%s': %.10g is outside [%g, %g]", name, v, lo, hi);
        lexer.Fail(line_no, f.column, buf);
      }
      return v;
    };
    const std::string id =
        has("id") ? std::string(fields[column.at("id")].text) : std::to_string(rows + 1);
    if (mode == ApplyMode::kLocate) {
      GimbalReading r;
      r.az_deg = number("gimbal_az_deg", -360, 360);
      r.el_deg = number("gimbal_el_deg", -90, 90);
      r.range = number("gimbal_range_m", 1e-9, 1e12);
      const LocatedTarget t = LocateTarget(cal, cov, r);
      out += internal::QuoteField(id) + "," + Format(t.target_in_local.x(), 6) + "," +
             Format(t.target_in_local.y(), 6) + "," + Format(t.target_in_local.z(), 6);
      if (frame) {
        const GeodeticPosition g = frame->GeodeticFromLocal(t.target_in_local);
        out += "," + Format(g.lat_deg, 10) + "," + Format(g.lon_deg, 10) + "," + Format(g.h_m, 4);
      }
      for (int k = 0; k < 3; ++k)
        out += "," + (t.covariance ? Format(std::sqrt(std::max(0.0, (*t.covariance)(k, k))), 5)
                                   : std::string());
      out += "\n";
    } else {
      Eigen::Vector3d x;
      switch (target) {
        case Target::kLocal:
          x = Eigen::Vector3d(number("target_east_m", -1e12, 1e12),
                              number("target_north_m", -1e12, 1e12),
                              number("target_up_m", -1e12, 1e12));
          break;
        case Target::kGeodetic:
          x = frame->LocalFromGeodetic({number("target_lat_deg", -90, 90),
                                        number("target_lon_deg", -180, 360),
                                        number("target_h_m", -1e5, 1e5)});
          break;
        case Target::kRefGeodetic:
          x = frame->LocalFromGeodetic({number("ref_lat_deg", -90, 90),
                                        number("ref_lon_deg", -180, 360),
                                        number("ref_h_m", -1e5, 1e5)});
          break;
        case Target::kRefAzEl: {
          const double az = number("ref_az_deg", -360, 360), el = number("ref_el_deg", -90, 90);
          x = number("ref_range_m", 1e-9, 1e12) * UnitVectorFromAzEl(az, el, cal.convention);
          break;
        }
      }
      const GuidanceCommand g = PointAtTarget(cal, cov, x);
      out += internal::QuoteField(id) + "," + Format(g.command.az_deg, 10) + "," +
             Format(g.command.el_deg, 10) + "," + Format(g.command.range, 6);
      const double units[3] = {3600.0, 3600.0, 1.0};
      for (int k = 0; k < 3; ++k)
        out += "," + (g.covariance
                          ? Format(std::sqrt(std::max(0.0, (*g.covariance)(k, k))) * units[k], 4)
                          : std::string());
      out += "\n";
    }
    ++rows;
  }
  if (header_line == 0)
    lexer.Fail(1, 1, "empty file: no header line", "the input needs a header line and data lines");
  if (rows == 0) lexer.Fail(header_line, 1, "no data lines after the header");
  if (summary) {
    summary->mode = mode;
    summary->num_rows = rows;
    summary->has_uncertainty = cov.has_value();
  }
  return out;
}

}  // namespace eocal
