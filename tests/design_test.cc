// The tests of eocal/design.h, checked against an expectation computed independently.
#include "eocal/design.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "eocal/calibrate.h"
#include "eocal/compare.h"
#include "eocal/csv_reader.h"
#include "eocal/csv_writer.h"
#include "eocal/residuals.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {

namespace {

// n stars on the horizon (directions), identity calibration: the yaw moves every azimuth by the
// same angle, so its Fisher information is n (rad per deg / sigma_rad)^2 per deg^2; d moves every
// elevation the same way, with the same information; the translation has none.
ObservationSet HorizonStars(int n) {
  ObservationSet set;
  for (int i = 0; i < n; ++i) {
    Observation o;
    o.gimbal_az_deg = 360.0 * i / n;
    o.gimbal_el_deg = 0.0;
    o.target_in_local = UnitVectorFromAzEl(o.gimbal_az_deg, 0.0, set.convention);
    o.reference_is_direction = true;
    set.observations.push_back(o);
  }
  return set;
}

TEST(Design, FisherInformationMatchesTheClosedFormForStarsOnTheHorizon) {
  const ObservationSet set = HorizonStars(36);
  MeasurementSigmas sigmas;
  sigmas.angle_arcsec = 2.0;
  const auto info = FisherInformation(sigmas, set, Calibration());
  const double per_obs = std::pow(kRadPerDeg / (2.0 / kArcsecPerRad), 2);
  EXPECT_NEAR(info(kYaw, kYaw), 36 * per_obs, 1e-4 * 36 * per_obs);
  EXPECT_NEAR(info(kPitchOffset, kPitchOffset), 36 * per_obs, 1e-4 * 36 * per_obs);
  for (int k = kTx; k <= kTz; ++k) EXPECT_NEAR(info(k, k), 0.0, 1e-6) << ParameterName(k);
  // Halving the sigma quadruples the information.
  sigmas.angle_arcsec = 1.0;
  EXPECT_NEAR(FisherInformation(sigmas, set, Calibration())(kYaw, kYaw), 4 * info(kYaw, kYaw),
              1e-4 * info(kYaw, kYaw));
}

}  // namespace
}  // namespace eocal
