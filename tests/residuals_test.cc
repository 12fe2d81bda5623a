// The tests of eocal/residuals.h, checked against an expectation computed independently.
#include "eocal/residuals.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "eocal/calibrate.h"
#include "eocal/compare.h"
#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/design.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {

TEST(Residuals, AKnownReferenceErrorShowsAsItsResidual) {
  const Calibration c = Calibration::FromParameters({0.0, 0.0, 0.0}, Eigen::Vector3d::Zero(), 0.0,
                                                    AzimuthConvention::kNorthClockwise);
  ObservationSet set;
  const double az_err_deg = 2.0 / 3600, el_err_deg = -3.0 / 3600;
  for (double el : {0.0, 30.0, 60.0}) {
    Observation o;
    o.gimbal_az_deg = 100.0;
    o.gimbal_el_deg = el;
    o.gimbal_range = 1000.0;
    o.target_in_local = 1000.0 * UnitVectorFromAzEl(100.0 + az_err_deg, el + el_err_deg,
                                                    AzimuthConvention::kNorthClockwise);
    set.Add(o, "e" + std::to_string(static_cast<int>(el)));
  }
  ResidualStatistics stats;
  const std::vector<ObservationResidual> res = ComputeResiduals(c, set, &stats);
  ASSERT_EQ(res.size(), 3u);
  double sky2 = 0.0;
  for (size_t i = 0; i < res.size(); ++i) {
    EXPECT_NEAR(res[i].az_deg, az_err_deg, 1e-9);
    EXPECT_NEAR(res[i].el_deg, el_err_deg, 1e-9);
    EXPECT_NEAR(res[i].range, 0.0, 1e-6);
    const double cos_el = std::cos(DegToRad(set.observations[i].gimbal_el_deg + el_err_deg));
    sky2 += std::pow(2.0 * cos_el, 2) + 9.0;
  }
  EXPECT_NEAR(stats.rms_az_deg, az_err_deg, 1e-9);
  EXPECT_NEAR(stats.sky_rms_arcsec, std::sqrt(sky2 / 3), 1e-4);
  EXPECT_NEAR(stats.mean_el_deg, el_err_deg, 1e-9);
}

}  // namespace eocal
