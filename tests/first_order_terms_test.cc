// TPOINT's first-order terms: the harmonic grammar, the term ids, the corrections' formulas, the
// model's inverse with them, and a simulated star run that plants six harmonics and recovers them.
#include "eocal/first_order_terms.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "eocal/angles.h"
#include "eocal/calibration.h"
#include "eocal/parameters.h"
#include "eocal/refine.h"
#include "eocal/simulate.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

TEST(FirstOrderTerms, GrammarParsesTpointsHarmonics) {
  HarmonicTerm h;
  std::string error;
  ASSERT_TRUE(ParseHarmonic("HZCZ2SA", &h, &error)) << error;
  EXPECT_EQ(h.result, 'Z');
  ASSERT_EQ(h.components.size(), 2u);
  EXPECT_EQ(h.components[0].function, 'C');
  EXPECT_EQ(h.components[0].coordinate, 'Z');
  EXPECT_EQ(h.components[0].frequency, 2);
  EXPECT_EQ(h.components[1].frequency, 1);
  EXPECT_EQ(HarmonicName(h), "HZCZ2SA");
  for (const char* bad : {"HXSA", "HASA0", "HASA12", "HASQ", "HA", "HASASASASA", "HAS"}) {
    EXPECT_FALSE(ParseHarmonic(bad, &h, &error)) << bad;
    EXPECT_THAT(error, HasSubstr("not a harmonic term")) << bad;
  }
  // Frequency 1 is the default: HESE1 is HESE; names are case-insensitive; ids decode back.
  EXPECT_EQ(FindTerm("HESE1"), FindTerm("hese"));
  for (const char* name : {"HASA2", "HECE3", "HSSE5", "HZCZ2SA", "HACA9CE2SZ3"}) {
    const int id = FindTerm(name);
    ASSERT_GE(id, kFirstHarmonicTerm) << name;
    EXPECT_STREQ(TermName(id), name);
    EXPECT_EQ(InfoOfTerm(id).kind, ParameterKind::kFirstOrderTerm);
  }
  EXPECT_EQ(FindTerm("TX10"), kTermTX);
  EXPECT_EQ(FindTerm("nrx"), kTermNRX);
  EXPECT_THAT(UnknownTermText("HASA0"), HasSubstr("frequency"));
}

TEST(FirstOrderTerms, TermListsKeepTheListedOrderAndSpelling) {
  TermSet terms;
  std::string error;
  ASSERT_TRUE(ParseTermList("HESE, tx10, CA, NRX", &terms, &error)) << error;
  const std::vector<int> ids(terms.begin(), terms.end());
  EXPECT_EQ(ids, (std::vector<int>{FindTerm("HESE"), kTermTX, kTermCA, kTermNRX}));
  EXPECT_EQ(terms.Spelling(kTermTX), "TX10");
  EXPECT_TRUE(AnyFirstOrderTerm(terms) && AnyAxisTerm(terms));
  EXPECT_FALSE(ParseTermList("TX,TX10", &terms, &error));
  EXPECT_THAT(error, HasSubstr("twice"));
  std::vector<std::pair<int, double>> values;
  ASSERT_TRUE(ParseTermValues("HASA2:1.5,HESE:-20", &values, &error)) << error;
  EXPECT_EQ(values[1], std::make_pair(FindTerm("HESE"), -20.0));
  EXPECT_FALSE(ParseTermValues("HASA2:x", &values, &error));
  EXPECT_FALSE(ParseTermValues("HASA2:1e9", &values, &error));
}

// The formulas of first_order_terms.h, at one position, against direct evaluation.
TEST(FirstOrderTerms, CorrectionsFollowTpointsFormulas) {
  TermArguments at;
  at.observed_az = DegToRad(70.0), at.observed_el = DegToRad(35.0);
  at.encoder_az = DegToRad(70.1), at.encoder_el = DegToRad(35.05);
  const double a_t = M_PI - at.observed_az, e = at.observed_el, z = M_PI / 2 - e;
  auto check = [&](const char* name, double want_az, double want_el) {
    double d_az, d_el;
    FirstOrderBasis(FindTerm(name), at, &d_az, &d_el);
    EXPECT_NEAR(d_az, want_az, 1e-15) << name;
    EXPECT_NEAR(d_el, want_el, 1e-15) << name;
  };
  check("HASA2", -std::sin(2 * a_t), 0.0);
  check("HSSE5", -std::sin(5 * e) / std::cos(e), 0.0);
  check("HECA4", 0.0, std::cos(4 * a_t));
  check("HZCZ2SA", 0.0, -std::cos(2 * z) * std::sin(a_t));
  check("ACES", -std::sin(M_PI - at.encoder_az), 0.0);
  check("ECEC", 0.0, std::cos(at.encoder_el));
  check("NRX", -1.0, -std::sin(e));
  check("NRY", -std::tan(e), std::cos(e));
}

// Guidance and localisation invert each other with first-order terms (evaluated at the target's
// direction from the local origin): the command for a target reads back to it.
TEST(FirstOrderTerms, CommandAndLocationInvertEachOther) {
  Calibration c = Calibration::FromParameters({0.01, -0.02, 12.0}, Eigen::Vector3d(0.1, -0.2, 0.3),
                                              0.05, AzimuthConvention::kNorthClockwise);
  c.terms.arcsec[kCA] = 30.0;
  for (const auto& [name, v] : {std::pair<const char*, double>{"HASA2", 40.0},
                                {"HESE", -200.0},
                                {"NRY", 25.0},
                                {"ACEC", 15.0}})
    c.SetTermValue(FindTerm(name), v);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(300, 800, 120), Eigen::Vector3d(-900, -40, 30),
                                   Eigen::Vector3d(50, -60, 400)}) {
    const GimbalReading cmd = GimbalCommandForTarget(c, x);
    EXPECT_LT((TargetInLocal(c, cmd) - x).norm(), 1e-7 * x.norm()) << x.transpose();
    const GimbalReading dir = GimbalCommandForDirection(c, x.normalized());
    EXPECT_LT((DirectionInLocal(c, dir.az_deg, dir.el_deg) - x.normalized()).norm(), 1e-11);
  }
}

// A star run with six planted harmonics (1" noise): each recovered within 3 sigma; the same run
// without them leaves a sky RMS well above the noise.
TEST(FirstOrderTerms, SimulatedStarRunRecoversPlantedHarmonics) {
  Calibration truth = Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d::Zero(), -0.05,
                                                  AzimuthConvention::kNorthClockwise);
  const std::pair<const char*, double> planted[] = {{"HASA2", 1.5},  {"HACA3", -2.5},
                                                    {"HESA2", 1.2},  {"HECE3", -20.0},
                                                    {"HSSE5", -0.9}, {"HZCZ2SA", 3.0}};
  RefineOptions options;
  options.loss = LossType::kNone;
  options.sigma_arcsec = 1.0;
  for (const auto& [name, v] : planted) {
    truth.SetTermValue(FindTerm(name), v);
    options.terms.Set(FindTerm(name));
  }
  SimulationOptions sim;
  sim.num_targets = 200;
  sim.min_el_deg = 15, sim.max_el_deg = 85;
  sim.angle_noise_arcsec = 1.0;
  sim.reference_ranges = false, sim.gimbal_ranges = false;
  sim.seed = 11;
  const SimulatedSurvey survey = Simulate(sim, truth);
  RefineResult result;
  RefineSummary summary;
  Refine(options, survey.observations, &result, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  for (const auto& [name, v] : planted) {
    const TermEstimate* e = FindTermEstimate(result.terms, FindTerm(name));
    ASSERT_TRUE(e != nullptr && e->sigma.value) << name;
    EXPECT_NEAR(e->value, v, 3 * *e->sigma.value) << name;
    EXPECT_LT(*e->sigma.value, 0.3) << name;
  }
  RefineResult rigid;
  RefineSummary rigid_summary;
  options.terms.clear();
  Refine(options, survey.observations, &rigid, &rigid_summary);
  EXPECT_GT(rigid.statistics.sky_rms_arcsec, 2.0 * result.statistics.sky_rms_arcsec);
}

// A ground survey with laser ranges: a harmonic and an encoder-centring term planted with the
// 7 parameters (sensor offset included), each recovered within 3 sigma.
TEST(FirstOrderTerms, GroundSurveyRecoversPlantedTermsWithTheOffset) {
  Calibration truth = Calibration::FromParameters({0.05, -0.08, 33.0}, {0.3, -0.2, 0.15}, 0.02,
                                                  AzimuthConvention::kNorthClockwise);
  truth.SetTermValue(FindTerm("HASA2"), 12.0);
  truth.SetTermValue(kTermECES, -25.0);
  SimulationOptions sim;
  sim.num_targets = 400;
  sim.min_el_deg = -2, sim.max_el_deg = 60;
  sim.angle_noise_arcsec = 2.0;
  sim.range_noise = 0.01;
  sim.seed = 21;
  RefineOptions options;
  options.sigma_arcsec = 2.0;
  options.sigma_range = 0.01;
  options.loss = LossType::kNone;
  options.terms.Set(FindTerm("HASA2"));
  options.terms.Set(kTermECES);
  RefineResult result;
  RefineSummary summary;
  Refine(options, Simulate(sim, truth).observations, &result, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  for (const auto& [term, v] :
       {std::pair<int, double>{FindTerm("HASA2"), 12.0}, {kTermECES, -25.0}}) {
    const TermEstimate* e = FindTermEstimate(result.terms, term);
    ASSERT_TRUE(e != nullptr && e->sigma.value) << TermName(term);
    EXPECT_NEAR(e->value, v, 3 * *e->sigma.value) << TermName(term);
  }
  const Eigen::Vector3d t = result.calibration.translation_in_gimbal;
  EXPECT_LT((t - Eigen::Vector3d(0.3, -0.2, 0.15)).norm(), 0.05);
}

}  // namespace
}  // namespace eocal
