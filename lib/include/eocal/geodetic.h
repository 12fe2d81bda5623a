// WGS84 geodetic positions <-> the local East-North-Up frame at the station, exactly
// (GeographicLib::LocalCartesian: geodetic -> ECEF -> rotation to ENU; no flat-earth
// approximation). Heights are ellipsoidal (WGS84), not above the geoid: GPS gives ellipsoidal
// heights; convert orthometric (mean-sea-level) heights first by adding the geoid undulation.
#ifndef EOCAL_GEODETIC_H_
#define EOCAL_GEODETIC_H_

#include <Eigen/Core>
#include <memory>
#include <string>

namespace eocal {

// A WGS84 position: latitude and longitude in degrees, ellipsoidal height in metres.
struct GeodeticPosition {
  double lat_deg = 0.0;  // [-90, 90]
  double lon_deg = 0.0;  // [-180, 360]
  double h_m = 0.0;      // ellipsoidal height
};

// Parses "LAT,LON,H" (degrees, degrees, metres). Throws eocal::Error with a hint when malformed
// or out of range (|lat| > 90, |lon| > 360, |h| > 1e5 m).
GeodeticPosition ParseStation(const std::string& text);

// Checks a geodetic position's ranges; throws eocal::Error naming `what` when invalid.
void ValidateGeodeticPosition(const GeodeticPosition& position, const std::string& what);

// The local ENU frame (x East, y North, z Up, metres) with its origin at a station.
class LocalGeodeticFrame {
 public:
  explicit LocalGeodeticFrame(const GeodeticPosition& station);
  ~LocalGeodeticFrame();
  LocalGeodeticFrame(const LocalGeodeticFrame&) = delete;
  LocalGeodeticFrame& operator=(const LocalGeodeticFrame&) = delete;

  const GeodeticPosition& station() const { return station_; }
  // WGS84 -> local ENU, metres.
  Eigen::Vector3d LocalFromGeodetic(const GeodeticPosition& position) const;
  // Local ENU (metres) -> WGS84.
  GeodeticPosition GeodeticFromLocal(const Eigen::Vector3d& position_in_local) const;

 private:
  struct Impl;
  GeodeticPosition station_;
  std::unique_ptr<Impl> impl_;
};

// Terrestrial refraction: the apparent position of a target at `target_in_local` (ENU metres) for
// refraction coefficient k, its elevation raised by k D / (2 R) radians at horizontal distance D
// (R the mean Earth radius, 6371 km), range and azimuth kept. k = 0 returns the target.
Eigen::Vector3d ApparentTargetWithRefraction(const Eigen::Vector3d& target_in_local, double k);

}  // namespace eocal

#endif  // EOCAL_GEODETIC_H_
