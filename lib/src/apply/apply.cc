#include "eocal/apply.h"

#include <cmath>
#include <cstdio>

#include "eocal/calibration_json.h"
#include "eocal/tpoint.h"
#include "io/csv_lexer.h"
#include "io/csv_table.h"
#include "io/file_text.h"

namespace eocal {
namespace {

using internal::Field;
namespace lim = limits;

std::string Format(double v, int decimals) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// The first `cells` sigmas (sqrt of the diagonal, times units) of a covariance as CSV cells, or
// empty cells.
template <typename Matrix>
std::string SigmaCells(const std::optional<Matrix>& cov, const double* units, int cells,
                       int decimals) {
  std::string out;
  for (int k = 0; k < cells; ++k)
    out += "," + (cov ? Format(std::sqrt(std::max(0.0, (*cov)(k, k))) * units[k], decimals)
                      : std::string());
  return out;
}

constexpr char kTargetsHint[] =
    "guidance needs target_east_m,target_north_m,target_up_m or target_lat_deg,target_lon_deg,"
    "target_h_m (with --station) or ref_az_deg,ref_el_deg,ref_range_m";

// One run of `eocal apply` over a CSV: the header decides the mode and the target form; each row
// becomes one output line.
class ApplyRun {
 public:
  ApplyRun(const CalibrationRecord& record, const std::string& source, const ApplyOptions& options)
      : cal_(record.calibration),
        cov_(record.covariance),
        lexer_(source),
        mode_(options.mode),
        south_zero_(options.south_zero_azimuth) {
    if (south_zero_ && cal_.convention != AzimuthConvention::kNorthClockwise)
      throw Error("S=0 azimuths need a north_cw calibration");
    if (cov_ && !cov_->allFinite()) cov_.reset();
    if (options.station) frame_.emplace(*options.station);
  }

  std::string Run(std::string_view text, ApplySummary* summary) {
    internal::ContentLines lines(internal::StripBom(text), lexer_, 1 << 16, "#", "an input line");
    std::vector<Field> fields;
    header_ = internal::ReadCsvHeader(&lines, &lexer_, &fields,
                                      "the input needs a header line and data lines");
    ReadHeader();
    std::string_view line;
    while (lines.Next(&line, &line_no_)) {
      lexer_.Split(line, line_no_, &fields);
      header_.CheckFieldCount(fields, line, line_no_, lexer_,
                              "every line needs one value per header column");
      fields_ = &fields;
      out_ += mode_ == ApplyMode::kLocate ? LocateRow() : PointRow();
      ++rows_;
    }
    if (rows_ == 0) lexer_.Fail(header_.line, 1, "no data lines after the header");
    if (summary) {
      summary->mode = mode_;
      summary->num_rows = rows_;
      summary->has_uncertainty = cov_.has_value();
    }
    return out_;
  }

 private:
  enum class Target { kLocal, kGeodetic, kRefAzEl, kRefGeodetic };

  void ReadHeader() {
    if (mode_ == ApplyMode::kAuto)
      mode_ = header_.Has("gimbal_az_deg") ? ApplyMode::kLocate : ApplyMode::kPoint;
    if (mode_ == ApplyMode::kLocate) {
      header_.Require({"gimbal_az_deg", "gimbal_el_deg"}, lexer_,
                      "localisation needs gimbal_az_deg, gimbal_el_deg and, for targets at a "
                      "finite distance, gimbal_range_m (degrees, metres)");
      directions_ = !header_.Has("gimbal_range_m");
      if (directions_) {
        if (frame_) FailUnusedStation("readings without gimbal_range_m locate directions");
        out_ = "id,az_deg,el_deg,sigma_az_arcsec,sigma_el_arcsec\n";
        return;
      }
      out_ = "id,east_m,north_m,up_m";
      if (frame_) out_ += ",lat_deg,lon_deg,h_m";
      out_ += ",sigma_east_m,sigma_north_m,sigma_up_m\n";
      return;
    }
    auto any = [&](std::initializer_list<const char*> names) {
      for (const char* n : names)
        if (header_.Has(n)) return true;
      return false;
    };
    if (any({"target_east_m", "target_north_m", "target_up_m"})) {
      target_ = Target::kLocal;
      header_.Require({"target_east_m", "target_north_m", "target_up_m"}, lexer_, kTargetsHint);
    } else if (any({"target_lat_deg", "target_lon_deg", "target_h_m"})) {
      target_ = Target::kGeodetic;
      header_.Require({"target_lat_deg", "target_lon_deg", "target_h_m"}, lexer_, kTargetsHint);
    } else if (header_.Has("ref_lat_deg")) {
      target_ = Target::kRefGeodetic;
      header_.Require({"ref_lat_deg", "ref_lon_deg", "ref_h_m"}, lexer_, kTargetsHint);
    } else {
      target_ = Target::kRefAzEl;
      header_.Require({"ref_az_deg", "ref_el_deg"}, lexer_, kTargetsHint);
    }
    const bool wgs84 = target_ == Target::kGeodetic || target_ == Target::kRefGeodetic;
    if (wgs84 && !frame_)
      lexer_.Fail(header_.line, 1, "WGS84 targets need the station",
                  "give --station=LAT,LON,H (degrees, degrees, ellipsoidal metres)");
    if (!wgs84 && frame_) FailUnusedStation("the targets are in the local frame");
    out_ =
        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,sigma_az_arcsec,sigma_el_arcsec,sigma_"
        "range_m\n";
  }

  // The station (ApplyOptions::station, --station) is used for WGS84 positions only.
  [[noreturn]] void FailUnusedStation(const std::string& why) const {
    lexer_.Fail(header_.line, 1, "--station has no effect: " + why + ", with no WGS84 position",
                "drop --station (it adds WGS84 columns to a localisation with ranges, and "
                "places WGS84 targets)");
  }

  // The required number in column `name`, within [lo, hi].
  double Number(const char* name, double lo, double hi) const {
    const Field& f = (*fields_)[header_.Find(name)];
    if (f.text.empty())
      lexer_.Fail(line_no_, f.column, std::string("column '") + name + "' is empty",
                  "this value is required");
    const double v = lexer_.Number(f, line_no_, name);
    if (v < lo || v > hi) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "column '%s': %.10g is outside [%g, %g]", name, v, lo, hi);
      lexer_.Fail(line_no_, f.column, buf);
    }
    return v;
  }

  std::string Id() const {
    const int k = header_.Find("id");
    return k >= 0 ? std::string((*fields_)[k].text) : std::to_string(rows_ + 1);
  }

  // An azimuth read from the input, in the calibration's convention; and one for the output.
  double AzimuthIn(double az) const { return south_zero_ ? 180.0 - az : az; }
  double AzimuthOut(double az) const { return south_zero_ ? WrapDeg360(180.0 - az) : az; }

  std::string LocateDirectionRow() const {
    const double az =
        AzimuthIn(Number("gimbal_az_deg", -lim::kMaxAbsAzimuthDeg, lim::kMaxAbsAzimuthDeg));
    const double el = Number("gimbal_el_deg", lim::kMinElevationDeg, lim::kMaxFace2ElevationDeg);
    const LocatedDirection d = LocateDirection(cal_, cov_, az, el);
    const double units[2] = {3600.0, 3600.0};  // azimuth and elevation, arcsec
    return internal::QuoteTextCell(Id()) + "," + Format(AzimuthOut(d.az_deg), 10) + "," +
           Format(d.el_deg, 10) + SigmaCells(d.covariance, units, 2, 4) + "\n";
  }

  std::string LocateRow() const {
    if (directions_) return LocateDirectionRow();
    GimbalReading r;
    r.az_deg = AzimuthIn(Number("gimbal_az_deg", -lim::kMaxAbsAzimuthDeg, lim::kMaxAbsAzimuthDeg));
    r.el_deg = Number("gimbal_el_deg", lim::kMinElevationDeg, lim::kMaxElevationDeg);
    r.range = Number("gimbal_range_m", 1e-9, lim::kMaxRange);
    const LocatedTarget t = LocateTarget(cal_, cov_, r);
    std::string out = internal::QuoteTextCell(Id()) + "," + Format(t.target_in_local.x(), 6) + "," +
                      Format(t.target_in_local.y(), 6) + "," + Format(t.target_in_local.z(), 6);
    if (frame_) {
      const GeodeticPosition g = frame_->GeodeticFromLocal(t.target_in_local);
      out += "," + Format(g.lat_deg, 10) + "," + Format(g.lon_deg, 10) + "," + Format(g.h_m, 4);
    }
    const double units[3] = {1.0, 1.0, 1.0};
    return out + SigmaCells(t.covariance, units, 3, 5) + "\n";
  }

  Eigen::Vector3d TargetOfRow() const {
    const double r = lim::kMaxRange;
    switch (target_) {
      case Target::kLocal:
        return Eigen::Vector3d(Number("target_east_m", -r, r), Number("target_north_m", -r, r),
                               Number("target_up_m", -r, r));
      case Target::kGeodetic:
        return frame_->LocalFromGeodetic(
            {Number("target_lat_deg", lim::kMinLatitudeDeg, lim::kMaxLatitudeDeg),
             Number("target_lon_deg", lim::kMinLongitudeDeg, lim::kMaxLongitudeDeg),
             Number("target_h_m", -lim::kMaxAbsHeightM, lim::kMaxAbsHeightM)});
      case Target::kRefGeodetic:
        return frame_->LocalFromGeodetic(
            {Number("ref_lat_deg", lim::kMinLatitudeDeg, lim::kMaxLatitudeDeg),
             Number("ref_lon_deg", lim::kMinLongitudeDeg, lim::kMaxLongitudeDeg),
             Number("ref_h_m", -lim::kMaxAbsHeightM, lim::kMaxAbsHeightM)});
      case Target::kRefAzEl:
        break;
    }
    const double az =
        AzimuthIn(Number("ref_az_deg", -lim::kMaxAbsAzimuthDeg, lim::kMaxAbsAzimuthDeg));
    const double el = Number("ref_el_deg", lim::kMinElevationDeg, lim::kMaxElevationDeg);
    const Eigen::Vector3d u = UnitVectorFromAzEl(az, el, cal_.convention);
    const int k = header_.Find("ref_range_m");
    if (k < 0 || (*fields_)[k].text.empty()) return u;  // a direction (flagged by IsDirection())
    return Number("ref_range_m", 1e-9, r) * u;
  }

  // True when the row's target is a direction (ref_az_deg, ref_el_deg without a range).
  bool IsDirection() const {
    if (target_ != Target::kRefAzEl) return false;
    const int k = header_.Find("ref_range_m");
    return k < 0 || (*fields_)[k].text.empty();
  }

  std::string PointRow() const {
    const bool direction = IsDirection();
    const Eigen::Vector3d x = TargetOfRow();
    if (!direction && IsAtSensorOrigin(cal_, x))
      lexer_.Fail(line_no_, 1,
                  "the target is at the sensor's origin: there is no direction to point at",
                  "a target must be away from the tracker");
    const GuidanceCommand g =
        direction ? PointAtDirection(cal_, cov_, x) : PointAtTarget(cal_, cov_, x);
    const double units[3] = {3600.0, 3600.0, 1.0};
    // A direction has no range: its range and range-sigma cells stay empty.
    const std::string sigmas = direction ? SigmaCells(g.covariance, units, 2, 4) + ","
                                         : SigmaCells(g.covariance, units, 3, 4);
    return internal::QuoteTextCell(Id()) + "," + Format(AzimuthOut(g.command.az_deg), 10) + "," +
           Format(g.command.el_deg, 10) + "," +
           (direction ? std::string() : Format(g.command.range, 6)) + sigmas + "\n";
  }

  const Calibration& cal_;
  std::optional<ParameterCovariance> cov_;
  std::optional<LocalGeodeticFrame> frame_;
  internal::CsvLexer lexer_;
  ApplyMode mode_;
  bool south_zero_ = false, directions_ = false;
  Target target_ = Target::kLocal;
  internal::CsvHeader header_;
  const std::vector<Field>* fields_ = nullptr;
  int line_no_ = 0, rows_ = 0;
  std::string out_;
};

}  // namespace

std::string ApplyCalibrationToCsv(const CalibrationRecord& record, std::string_view text,
                                  const std::string& source, const ApplyOptions& options,
                                  ApplySummary* summary) {
  return ApplyRun(record, source, options).Run(text, summary);
}

std::string ApplyCalibrationToCsvFile(const CalibrationRecord& calibration, const std::string& path,
                                      size_t max_bytes, const ApplyOptions& options,
                                      ApplySummary* summary) {
  return ApplyCalibrationToCsv(calibration, ReadFileToString(path, max_bytes), path, options,
                               summary);
}

CalibrationFile ReadCalibrationFile(const std::string& path, size_t max_bytes) {
  const std::string text = ReadFileToString(path, max_bytes);
  const size_t bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  const size_t first = text.find_first_not_of(" \t\r\n", bom);
  CalibrationFile file;
  // A JSON document (an object; an array is a JSON error, not a term list) or a term list.
  if (first != std::string::npos && text[first] != '{' && text[first] != '[') {
    const TpointTermList list = ParseTpointTermList(text, path);
    file.record = RecordFromTermList(list, path);
    file.south_zero_azimuth = list.south_zero;
  } else {
    file.record = ParseCalibrationJson(text, path);
  }
  return file;
}

}  // namespace eocal
