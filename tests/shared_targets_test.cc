// A survey whose readings share targets (`eocal calibrate --targets`): against calibrate on the
// same references when every target is seen once, and against the truth when targets are seen
// several times (their survey error then counts once, which per-reading sigmas cannot say).
#include "eocal/shared_targets.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eocal/angles.h"
#include "eocal/calibrate.h"
#include "eocal/error.h"
#include "eocal/geodetic.h"
#include "eocal/network_csv.h"

namespace eocal {
namespace {

SiteSimulationOptions OneSurvey(double target_sigma, int sightings, std::uint64_t seed) {
  SiteSimulationOptions sim;
  sim.num_trackers = 1;
  sim.num_targets = 40;
  sim.known_fraction = 1.0;
  sim.target_sigma = target_sigma;
  sim.sightings = sightings;
  sim.seed = seed;
  return sim;
}

CalibrateOptions Options(LossType loss) {
  CalibrateOptions options;
  options.refine.loss = loss;
  options.refine.sigma_arcsec = 2.0;
  options.refine.sigma_range = 0.005;
  return options;
}

// The survey as calibrate reads it: each reading with its target's surveyed position and sigma.
ObservationSet WithReferences(const Network& survey) {
  ObservationSet set;
  for (const NetworkObservation& o : survey.observations) {
    const NetworkTarget& t = survey.targets[o.target];
    Observation reading;
    reading.gimbal_az_deg = o.gimbal_az_deg;
    reading.gimbal_el_deg = o.gimbal_el_deg;
    reading.gimbal_range = o.gimbal_range;
    reading.target_in_local = t.surveyed_in_site;
    set.Add(reading, t.id, t.sigma);
  }
  return set;
}

Eigen::Matrix<double, 7, 1> Difference(const Calibration& a, const Calibration& b) {
  Eigen::Matrix<double, 7, 1> e = a.ParameterVector() - b.ParameterVector();
  for (int k = 0; k < 3; ++k) e[k] = WrapDeg180(e[k]);
  return e;
}

// Targets seen once each: the shared targets' adjustment and calibrate's errors-in-variables fit
// (each reading's target marginalised, pointing_residual.h) are the same model, two solvers.
void ExpectTheFitOfTheReferences(double target_sigma, double tolerance_in_sigmas) {
  const SimulatedSite site = SimulateSite(OneSurvey(target_sigma, 1, 7));
  const CalibrateOptions options = Options(LossType::kNone);
  const SharedTargetsCalibration c = CalibrateWithTargets(options, site.network);
  CalibrationRecord record;
  CalibrateSummary summary;
  Calibrate(options, WithReferences(site.network), &record, &summary);
  ASSERT_TRUE(c.record.usable);
  ASSERT_TRUE(record.usable);
  const Eigen::Matrix<double, 7, 1> d = Difference(c.record.calibration, record.calibration);
  for (int p = 0; p < 7; ++p) {
    const double sigma = std::sqrt((*record.covariance)(p, p));
    EXPECT_LT(std::abs(d[p]), tolerance_in_sigmas * sigma) << ParameterName(p);
    EXPECT_NEAR(std::sqrt((*c.record.covariance)(p, p)), sigma, 1e-3 * sigma) << ParameterName(p);
  }
  EXPECT_NEAR(c.result.variance_factor, record.refinement->summary.variance_factor,
              1e-3 * record.refinement->summary.variance_factor);
  EXPECT_EQ(c.result.redundancy, record.refinement->summary.redundancy);
}

TEST(SharedTargets, ExactTargetsSeenOnceGiveCalibratesFit) {
  ExpectTheFitOfTheReferences(0.0, 1e-6);
}

TEST(SharedTargets, SurveyedTargetsSeenOnceGiveCalibratesErrorsInVariablesFit) {
  ExpectTheFitOfTheReferences(0.02, 1e-3);
}

// Normalised errors of the 7 parameters over `surveys` surveys of targets seen 5 times each:
// from the shared targets' covariance, and from calibrate's with each reading's own sigma.
struct Spread {
  double shared = 0.0, per_reading = 0.0;  // the normalised errors' standard deviation
};

Spread NormalisedErrors(int surveys) {
  double sum_shared = 0.0, sum_per_reading = 0.0;
  int n = 0;
  for (int s = 0; s < surveys; ++s) {
    const SimulatedSite site = SimulateSite(OneSurvey(0.02, 5, 100 + s));
    const CalibrateOptions options = Options(LossType::kNone);
    const SharedTargetsCalibration c = CalibrateWithTargets(options, site.network);
    CalibrationRecord record;
    CalibrateSummary summary;
    Calibrate(options, WithReferences(site.network), &record, &summary);
    const auto e_shared = Difference(c.record.calibration, site.truth[0]);
    const auto e_per_reading = Difference(record.calibration, site.truth[0]);
    for (int p = 0; p < 7; ++p) {
      sum_shared += e_shared[p] * e_shared[p] / (*c.record.covariance)(p, p);
      sum_per_reading += e_per_reading[p] * e_per_reading[p] / (*record.covariance)(p, p);
      ++n;
    }
  }
  return {std::sqrt(sum_shared / n), std::sqrt(sum_per_reading / n)};
}

TEST(SharedTargets, RepeatedSightingsCountTheSurveyErrorOnce) {
  const Spread spread = NormalisedErrors(60);
  // 420 normalised errors: their SD is within +-10% of 1 at about 3.5 standard errors.
  EXPECT_GT(spread.shared, 0.9);
  EXPECT_LT(spread.shared, 1.1);
  // Each reading's own sigma counts a target's error five times, as if independent: the
  // covariance is too small (the errors about twice their stated sigmas).
  EXPECT_GT(spread.per_reading, 1.5);
}

TEST(SharedTargets, AMisSurveyedTargetIsNamed) {
  SimulatedSite site = SimulateSite(OneSurvey(0.02, 3, 11));
  site.network.targets[4].surveyed_in_site += Eigen::Vector3d(0.0, 0.0, 0.4);  // 20 sigma up
  const SharedTargetsCalibration c = CalibrateWithTargets(Options(LossType::kCauchy), site.network);
  EXPECT_TRUE(c.result.targets[4].mis_surveyed);
  EXPECT_EQ(c.result.num_mis_surveyed, 1);
  EXPECT_EQ(c.result.num_outliers, 0);  // its readings are not blamed
  EXPECT_TRUE(c.record.usable);
}

TEST(SharedTargets, RecordHasEveryReadingsResidualAndTheOptionsThatActed) {
  const SimulatedSite site = SimulateSite(OneSurvey(0.02, 3, 5));
  CalibrateOptions options = Options(LossType::kCauchy);
  const SharedTargetsCalibration c = CalibrateWithTargets(options, site.network);
  ASSERT_EQ(c.record.residuals.size(), site.network.observations.size());
  EXPECT_EQ(c.record.residual_id(3), site.network.targets[1].id);  // 3 sightings per target
  ASSERT_TRUE(c.record.refinement.has_value());
  EXPECT_EQ(c.record.refinement->loss, "cauchy");
  EXPECT_TRUE(std::isfinite(c.record.predicted_pointing_arcsec));
  for (const auto& [name, value] : c.record.options)
    EXPECT_NE(name, "fix") << "an option that did not act is recorded";
  options.include_residuals = false;
  EXPECT_TRUE(CalibrateWithTargets(options, site.network).record.residuals.empty());
}

TEST(SharedTargets, OptionsThatTakeNoEffectAreNamed) {
  CalibrateOptions options;
  EXPECT_FALSE(FindOptionInertWithTargets(options, {"loss", "sigma_arcsec", "w_test_alpha"}));
  const auto fix = FindOptionInertWithTargets(options, {"loss", "fix"});
  ASSERT_TRUE(fix);
  EXPECT_EQ(fix->name, "fix");
  // The rigorous terms act; terms auto and a first-order term do not.
  ASSERT_TRUE(ParseTermList("CA,NPAE,RC", &options.refine.terms, nullptr));
  EXPECT_FALSE(FindOptionInertWithTargets(options, {"terms"}));
  options.select_terms = true;
  ASSERT_TRUE(FindOptionInertWithTargets(options, {"terms"}));
  options.select_terms = false;
  ASSERT_TRUE(ParseTermList("CA,ACEC", &options.refine.terms, nullptr));
  const auto first_order = FindOptionInertWithTargets(options, {"terms"});
  ASSERT_TRUE(first_order);
  EXPECT_NE(first_order->reason.find("ACEC"), std::string::npos) << first_order->reason;
  options.refine.terms.clear();
  options.method = Method::kSvd;
  const auto method = FindOptionInertWithTargets(options, {});
  ASSERT_TRUE(method);
  EXPECT_EQ(method->name, "method");
}

TEST(SharedTargets, NetworkOptionsAreCalibratesInTheirUnits) {
  CalibrateOptions options = Options(LossType::kHuber);
  EXPECT_DOUBLE_EQ(NetworkOptionsOf(options).loss_scale, 3.0);  // 0: 3 sigmas
  options.refine.loss_scale_arcsec = 8.0;
  EXPECT_DOUBLE_EQ(NetworkOptionsOf(options).loss_scale, 4.0);  // 8" over 2"
  options.refine.loss = LossType::kNone;
  EXPECT_FALSE(NetworkOptionsOf(options).refit_without_outliers);
}

NetworkCsv Csv(const char* name, const char* text) { return {name, text}; }

// WGS84 targets with the station: in its East-North-Up; the station with local targets is an
// error (it would take no effect).
TEST(SharedTargets, TheStationPlacesWgsTargetsAndIsAnErrorOtherwise) {
  const NetworkTracker tracker =
      SurveyTracker(CalibrateOptions(), AzimuthConvention::kNorthClockwise);
  const NetworkCsv readings = Csv("r.csv", "id,gimbal_az_deg,gimbal_el_deg\nA,10,1\n");
  const GeodeticPosition station{45.0, 7.0, 300.0};
  const Network wgs = ReadSurveyWithTargets(
      readings, Csv("t.csv", "id,lat_deg,lon_deg,h_m,sigma_m\nA,45,7,310,0.02\n"), tracker,
      station);
  EXPECT_NEAR((wgs.targets[0].surveyed_in_site - Eigen::Vector3d(0, 0, 10)).norm(), 0.0, 1e-6);
  try {
    ReadSurveyWithTargets(readings, Csv("t.csv", "id,e_m,n_m,u_m\nA,100,500,10\n"), tracker,
                          station);
    ADD_FAILURE() << "a station that takes no effect was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("t.csv: the station takes no effect"), std::string::npos)
        << e.what();
  }
}

TEST(SharedTargets, ReadingsNameOneTrackerAndTargetsOfTheFile) {
  const NetworkTracker tracker =
      SurveyTracker(CalibrateOptions(), AzimuthConvention::kNorthClockwise);
  const NetworkCsv targets = Csv("targets.csv", "id,e_m,n_m,u_m,sigma_m\nA,100,500,10,0.02\n");
  const Network one = ReadSurveyWithTargets(
      Csv("r.csv", "tracker,id,gimbal_az_deg,gimbal_el_deg\nEO1,A,10,1\nEO1,A,10.001,1\n"), targets,
      tracker);
  EXPECT_EQ(one.trackers[0].name, "EO1");
  EXPECT_EQ(one.observations.size(), 2u);
  EXPECT_EQ(one.observations[1].target, 0);
  try {
    ReadSurveyWithTargets(
        Csv("r.csv", "tracker,id,gimbal_az_deg,gimbal_el_deg\nEO1,A,10,1\nEO2,A,10,1\n"), targets,
        tracker);
    ADD_FAILURE() << "a second tracker was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv:3:1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("second tracker 'EO2'"), std::string::npos) << e.what();
  }
  try {
    ReadSurveyWithTargets(Csv("r.csv", "id,gimbal_az_deg,gimbal_el_deg\nB,10,1\n"), targets,
                          tracker);
    ADD_FAILURE() << "a target not in the file was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("r.csv:2:1: target 'B' is not in the targets file"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace eocal
