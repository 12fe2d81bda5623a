#include "eocal/geodetic.h"

#include <GeographicLib/LocalCartesian.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "eocal/error.h"

namespace eocal {

void ValidateGeodeticPosition(const GeodeticPosition& p, const std::string& what) {
  if (!std::isfinite(p.lat_deg) || !std::isfinite(p.lon_deg) || !std::isfinite(p.h_m))
    throw Error(what + ": latitude, longitude and height must be finite numbers");
  if (p.lat_deg < -90.0 || p.lat_deg > 90.0)
    throw Error(what + ": latitude " + std::to_string(p.lat_deg) + " deg is outside [-90, 90]",
                "latitude comes first: LAT,LON,H in degrees, degrees, metres");
  if (p.lon_deg < -180.0 || p.lon_deg > 360.0)
    throw Error(what + ": longitude " + std::to_string(p.lon_deg) + " deg is outside [-180, 360]");
  if (std::abs(p.h_m) > 1e5)
    throw Error(
        what + ": height " + std::to_string(p.h_m) + " m is not a plausible ellipsoidal height",
        "heights are metres above the WGS84 ellipsoid");
}

GeodeticPosition ParseStation(const std::string& text) {
  const std::string hint =
      "write --station=LAT,LON,H, e.g. --station=34.5,108.9,420.0 (degrees, degrees, ellipsoidal "
      "metres)";
  std::vector<double> values;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string field = text.substr(start, comma - start);
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(field.c_str(), &end);
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (field.empty() || end == field.c_str() || *end != '\0' || errno == ERANGE)
      throw Error("invalid --station '" + text + "': '" + field + "' is not a number", hint);
    values.push_back(v);
    start = comma + 1;
  }
  if (values.size() != 3)
    throw Error("invalid --station '" + text + "': expected 3 values, found " +
                    std::to_string(values.size()),
                hint);
  GeodeticPosition p{values[0], values[1], values[2]};
  ValidateGeodeticPosition(p, "invalid --station '" + text + "'");
  return p;
}

struct LocalGeodeticFrame::Impl {
  GeographicLib::LocalCartesian cartesian;
  explicit Impl(const GeodeticPosition& s) : cartesian(s.lat_deg, s.lon_deg, s.h_m) {}
};

LocalGeodeticFrame::LocalGeodeticFrame(const GeodeticPosition& station)
    : station_(station), impl_(std::make_unique<Impl>(station)) {}
LocalGeodeticFrame::~LocalGeodeticFrame() = default;

Eigen::Vector3d LocalGeodeticFrame::LocalFromGeodetic(const GeodeticPosition& p) const {
  Eigen::Vector3d out;
  impl_->cartesian.Forward(p.lat_deg, p.lon_deg, p.h_m, out.x(), out.y(), out.z());
  return out;
}

GeodeticPosition LocalGeodeticFrame::GeodeticFromLocal(const Eigen::Vector3d& x) const {
  GeodeticPosition p;
  impl_->cartesian.Reverse(x.x(), x.y(), x.z(), p.lat_deg, p.lon_deg, p.h_m);
  return p;
}

Eigen::Vector3d ApparentTargetWithRefraction(const Eigen::Vector3d& x, double k) {
  constexpr double kEarthRadiusM = 6371000.0;
  const double d = std::hypot(x.x(), x.y());
  if (k == 0.0 || !(d > 0.0)) return x;
  const double range = x.norm();
  const double el = std::atan2(x.z(), d) + k * d / (2.0 * kEarthRadiusM);
  return Eigen::Vector3d(x.x() / d * range * std::cos(el), x.y() / d * range * std::cos(el),
                         range * std::sin(el));
}

}  // namespace eocal
