#include "eocal/apply.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

#include "eocal/refine.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

CalibrationRecord Record(bool with_covariance) {
  CalibrationRecord r;
  r.method = "ceres";
  r.calibration = Calibration::FromParameters({0.2, -0.3, 15.0}, Eigen::Vector3d(0.4, -0.2, 0.3),
                                              0.05, AzimuthConvention::kNorthClockwise);
  if (with_covariance) {
    ParameterCovariance c = ParameterCovariance::Zero();
    const double s[7] = {1e-4, 1e-4, 2e-4, 0.01, 0.01, 0.02, 1e-4};
    for (int k = 0; k < 7; ++k) c(k, k) = s[k] * s[k];
    r.covariance = c;
  }
  return r;
}

TEST(Apply, LocateAndPointInvertEachOther) {
  const CalibrationRecord rec = Record(true);
  const std::string located = ApplyCalibrationToCsv(
      rec, "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nA,10,5,1500\nB,200,30,800\n", "in.csv",
      ApplyOptions());
  EXPECT_THAT(located, HasSubstr("id,east_m,north_m,up_m,sigma_east_m"));
  // Feed the located positions back for guidance.
  std::string targets = "id,target_east_m,target_north_m,target_up_m\n";
  std::istringstream lines(located);
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    targets += f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "\n";
  }
  const std::string pointed = ApplyCalibrationToCsv(rec, targets, "t.csv", ApplyOptions());
  std::istringstream back(pointed);
  std::getline(back, line);
  EXPECT_EQ(line,
            "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,sigma_az_arcsec,sigma_el_arcsec,sigma_"
            "range_m");
  const double expected[2][3] = {{10, 5, 1500}, {200, 30, 800}};
  for (int row = 0; row < 2; ++row) {
    ASSERT_TRUE(std::getline(back, line));
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');  // id
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 6u) << line;
    // Positions are written to the micrometre: angles back to ~1e-9 deg.
    EXPECT_NEAR(v[0], expected[row][0], 1e-7);
    EXPECT_NEAR(v[1], expected[row][1], 1e-7);
    EXPECT_NEAR(v[2], expected[row][2], 1e-5);
    EXPECT_GT(v[3], 0.0);  // sigmas present
  }
}

// An id that a spreadsheet would run as a formula gets a leading apostrophe in the results CSV
// (issue 26, 15); others are written as given.
TEST(Apply, AFormulaLikeIdIsNotAFormulaInTheOutput) {
  const std::string out = ApplyCalibrationToCsv(
      Record(false),
      "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\n=1+2,10,5,100\n@x,11,5,100\nT1,12,5,100\n",
      "in.csv", ApplyOptions());
  EXPECT_NE(out.find("\n\"'=1+2\","), std::string::npos) << out;
  EXPECT_NE(out.find("\n\"'@x\","), std::string::npos) << out;
  EXPECT_NE(out.find("\nT1,"), std::string::npos) << out;
}

TEST(Apply, LibraryRoundTripAndPropagatedSigma) {
  const CalibrationRecord rec = Record(true);
  const GimbalReading reading{33.0, 12.0, 2500.0};
  const LocatedTarget t = LocateTarget(rec.calibration, rec.covariance, reading);
  const GuidanceCommand g = PointAtTarget(rec.calibration, rec.covariance, t.target_in_local);
  EXPECT_NEAR(g.command.az_deg, 33.0, 1e-9);
  EXPECT_NEAR(g.command.el_deg, 12.0, 1e-9);
  EXPECT_NEAR(g.command.range, 2500.0, 1e-7);
  ASSERT_TRUE(t.covariance && g.covariance);
  // At 2.5 km a yaw sigma of 2e-4 deg moves the target by about 2500 * 3.5e-6 = 8.7 mm sideways;
  // the translation sigmas add 1-2 cm: the horizontal sigma is centimetres, not metres or microns.
  const double horizontal = std::sqrt((*t.covariance)(0, 0) + (*t.covariance)(1, 1));
  EXPECT_GT(horizontal, 0.005);
  EXPECT_LT(horizontal, 0.05);
  // The commanded elevation's sigma is dominated by the pitch offset (1e-4 deg) and the tilt.
  EXPECT_GT(std::sqrt((*g.covariance)(1, 1)), 0.5e-4);
  EXPECT_LT(std::sqrt((*g.covariance)(1, 1)), 5e-4);
}

TEST(Apply, GeodeticTargetsAndOutputNeedTheStation) {
  const CalibrationRecord rec = Record(false);
  EXPECT_THROW(ApplyCalibrationToCsv(rec, "target_lat_deg,target_lon_deg,target_h_m\n34,108,400\n",
                                     "t.csv", ApplyOptions()),
               Error);
  ApplyOptions with_station;
  with_station.station = GeodeticPosition{34.0, 108.0, 400.0};
  const std::string out =
      ApplyCalibrationToCsv(rec, "id,target_lat_deg,target_lon_deg,target_h_m\nX,34.01,108.0,450\n",
                            "t.csv", with_station);
  EXPECT_THAT(out, HasSubstr("X,"));
  const std::string located = ApplyCalibrationToCsv(
      rec, "gimbal_az_deg,gimbal_el_deg,gimbal_range_m\n0,0,1000\n", "in.csv", with_station);
  EXPECT_THAT(located, HasSubstr("lat_deg,lon_deg,h_m"));
  // No covariance: the three sigma cells are empty.
  EXPECT_EQ(located.substr(located.size() - 4), ",,,\n");
}

TEST(Apply, BadInputHasLocations) {
  const CalibrationRecord rec = Record(false);
  try {
    ApplyCalibrationToCsv(rec, "gimbal_az_deg,gimbal_el_deg,gimbal_range_m\n1,2,x\n", "in.csv",
                          ApplyOptions());
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("in.csv:2:5"));
  }
  EXPECT_THROW(
      ApplyCalibrationToCsv(rec, "gimbal_az_deg,gimbal_range_m\n1,2\n", "in.csv", ApplyOptions()),
      Error);
  EXPECT_THROW(ApplyCalibrationToCsv(rec, "", "in.csv", ApplyOptions()), Error);
  EXPECT_THROW(ApplyCalibrationToCsv(rec, "target_east_m,target_north_m,target_up_m\n", "in.csv",
                                     ApplyOptions()),
               Error);
  EXPECT_THROW(ApplyCalibrationToCsv(rec, "gimbal_az_deg,gimbal_el_deg,gimbal_range_m\n1,95,3\n",
                                     "in.csv", ApplyOptions()),
               Error);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// Stars (targets at infinity): readings without a range give the corrected direction with its
// sigmas, and a direction target gives the command that points at it (no range).
TEST(Apply, DirectionsForTargetsAtInfinity) {
  const CalibrationRecord record = Record(true);
  const std::string out = ApplyCalibrationToCsv(
      record, "id,gimbal_az_deg,gimbal_el_deg\nA,45,10\nB,300,60\n", "stars.csv", ApplyOptions());
  std::istringstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "id,az_deg,el_deg,sigma_az_arcsec,sigma_el_arcsec");
  const double readings[2][2] = {{45, 10}, {300, 60}};
  for (const auto& r : readings) {
    ASSERT_TRUE(std::getline(in, line));
    double az, el, saz, sel;
    ASSERT_EQ(std::sscanf(line.c_str(), "%*[^,],%lf,%lf,%lf,%lf", &az, &el, &saz, &sel), 4) << line;
    const AzEl expected = AzElFromVector(DirectionInLocal(record.calibration, r[0], r[1]),
                                         record.calibration.convention);
    EXPECT_NEAR(az, expected.az_deg, 1e-9);
    EXPECT_NEAR(el, expected.el_deg, 1e-9);
    EXPECT_GT(saz, 0.0);
    EXPECT_GT(sel, 0.0);
    // Guidance at that direction returns the reading, with an empty range.
    char target[128];
    std::snprintf(target, sizeof(target), "id,ref_az_deg,ref_el_deg\nT,%.12f,%.12f\n", az, el);
    const std::string cmd = ApplyCalibrationToCsv(record, target, "t.csv", ApplyOptions());
    double gaz, gel;
    char rest[64] = "";
    ASSERT_EQ(std::sscanf(cmd.c_str() + cmd.find('\n') + 1, "T,%lf,%lf,%63s", &gaz, &gel, rest), 3)
        << cmd;
    EXPECT_NEAR(WrapDeg180(gaz - r[0]), 0.0, 1e-7);
    EXPECT_NEAR(gel, r[1], 1e-7);
    EXPECT_EQ(rest[0], ',') << "the range cell is empty for a direction: " << cmd;
  }
}

}  // namespace
}  // namespace eocal
