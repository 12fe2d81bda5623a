#include "eocal/geodetic.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "eocal/error.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

TEST(Geodetic, ParseStation) {
  const GeodeticPosition p = ParseStation("34.5, 108.25,420.5");
  EXPECT_DOUBLE_EQ(p.lat_deg, 34.5);
  EXPECT_DOUBLE_EQ(p.lon_deg, 108.25);
  EXPECT_DOUBLE_EQ(p.h_m, 420.5);
  for (const char* bad : {"", "1,2", "1,2,3,4", "a,2,3", "91,0,0", "0,400,0", "0,0,nan", "1,,3"}) {
    EXPECT_THROW(ParseStation(bad), Error) << bad;
  }
  try {
    ParseStation("95,10,3");
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("latitude 95"));
  }
}

TEST(Geodetic, LocalFrameRoundTripAndCurvature) {
  LocalGeodeticFrame frame(GeodeticPosition{45.0, 7.0, 300.0});
  const GeodeticPosition far{45.05, 7.08, 350.0};
  const Eigen::Vector3d x = frame.LocalFromGeodetic(far);
  const GeodeticPosition back = frame.GeodeticFromLocal(x);
  EXPECT_NEAR(back.lat_deg, far.lat_deg, 1e-11);
  EXPECT_NEAR(back.lon_deg, far.lon_deg, 1e-11);
  EXPECT_NEAR(back.h_m, far.h_m, 1e-6);
  // A point at the station's height ~8.5 km away lies below the tangent plane: the earth's
  // curvature drops it by about D^2 / (2 R) = 5.7 m (a flat-earth conversion would give 0).
  const Eigen::Vector3d level = frame.LocalFromGeodetic({45.0, 7.0 + 8500.0 / 78850.0, 300.0});
  EXPECT_NEAR(level.z(), -8500.0 * 8500.0 / (2 * 6.381e6), 0.3);
}

}  // namespace
}  // namespace eocal
