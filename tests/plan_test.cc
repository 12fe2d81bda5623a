// Survey planning, verified by simulation: the predicted sigmas are the Monte Carlo spread of
// the refinement's estimates, and a selected design beats random ones on the predicted and the
// simulated pointing error.
#include "eocal/plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "eocal/angles.h"
#include "eocal/error.h"
#include "eocal/refine.h"

namespace eocal {
namespace {

Calibration Truth() {
  return Calibration::FromParameters({0.1, -0.2, 12.0}, {0.15, -0.1, 0.25}, -0.05,
                                     AzimuthConvention::kNorthClockwise);
}

std::vector<PlanTarget> RandomGroundTargets(int n, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> az(0, 360), el(-2, 30), range(300, 3000);
  std::vector<PlanTarget> out(n);
  for (int i = 0; i < n; ++i) {
    out[i].id = "C" + std::to_string(i);
    out[i].target_in_local =
        range(*rng) * UnitVectorFromAzEl(az(*rng), el(*rng), AzimuthConvention::kNorthClockwise);
  }
  return out;
}

// One simulated survey of `targets`: the true readings with Gaussian noise (sigma on the sky for
// the azimuth, as the refinement whitens it).
ObservationSet Observe(const std::vector<PlanTarget>& targets, const PlanOptions& o,
                       std::mt19937_64* rng) {
  std::normal_distribution<double> z;
  ObservationSet set;
  for (const PlanTarget& t : targets) {
    const GimbalReading g = GimbalCommandForTarget(o.nominal, t.target_in_local);
    Observation obs;
    obs.target_in_local = t.target_in_local;
    const double s = o.sigmas.angle_arcsec / 3600;
    obs.gimbal_az_deg = g.az_deg + z(*rng) * s / std::cos(DegToRad(g.el_deg));
    obs.gimbal_el_deg = g.el_deg + z(*rng) * s;
    obs.gimbal_range = g.range + z(*rng) * o.sigmas.range;
    set.Add(obs, t.id);
  }
  return set;
}

// The plan of a survey of ground targets with laser ranges (0.3 m) about Truth().
PlanOptions GroundSurveyOptions() {
  PlanOptions o;
  o.nominal = Truth();
  o.sigmas.range = 0.3;
  return o;
}

RefineOptions FitOptions(const PlanOptions& o) {
  RefineOptions r;
  r.loss = LossType::kNone;
  r.sigma_arcsec = o.sigmas.angle_arcsec;
  r.sigma_range = o.sigmas.range;
  r.compute_residuals = false;
  return r;
}

// A long selection reports its progress after each selected target (issue 26, 11).
TEST(Plan, SelectionReportsItsProgress) {
  PlanOptions options;
  std::vector<int> calls;
  options.progress = [&](int done, int total) {
    EXPECT_EQ(total, 8);
    calls.push_back(done);
  };
  const std::vector<PlanTarget> grid =
      SkyGridTargets(30.0, {5.0, 30.0, 60.0}, AzimuthConvention::kNorthClockwise);
  EXPECT_EQ(SelectTargets(grid, 8, options).size(), 8u);
  EXPECT_EQ(calls, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
}

TEST(Plan, PredictedSigmasAreTheMonteCarloSpread) {
  std::mt19937_64 rng(11);
  PlanOptions o = GroundSurveyOptions();
  const std::vector<PlanTarget> targets = RandomGroundTargets(40, &rng);
  const PlanResult plan = PredictSurvey(targets, o);
  ASSERT_TRUE(plan.determined());
  const int trials = 400;  // the sd of an sd estimate: 1 / sqrt(2 x 400) = 3.5%
  std::vector<Eigen::Matrix<double, kNumParameters, 1>> est;
  for (int k = 0; k < trials; ++k) {
    RefineResult r;
    RefineSummary s;
    Refine(FitOptions(o), Observe(targets, o, &rng), &r, &s);
    est.push_back(r.calibration.ParameterVector());
  }
  for (int p = 0; p < kNumParameters; ++p) {
    double mean = 0, ss = 0;
    for (const auto& e : est) mean += e[p] / trials;
    for (const auto& e : est) ss += (e[p] - mean) * (e[p] - mean);
    const double sd = std::sqrt(ss / (trials - 1));
    EXPECT_NEAR(sd / *plan.sigmas[p].sigma.value, 1.0, 0.10) << plan.sigmas[p].name;
  }
  EXPECT_GT(plan.worst_pointing_arcsec, 0.0);
  EXPECT_GE(plan.worst_pointing_arcsec, plan.rms_pointing_arcsec);
}

// The on-sky error (arcsec) of pointing with `estimate` instead of the truth, RMS over the map.
double PointingError(const Calibration& estimate, const PlanOptions& o) {
  double ss = 0;
  int n = 0;
  for (double el = o.map_el_min_deg; el <= o.map_el_max_deg; el += o.map_el_step_deg) {
    for (double az = 0; az < 360; az += o.map_az_step_deg) {
      const Eigen::Vector3d u = UnitVectorFromAzEl(az, el, o.nominal.convention);
      const GimbalReading a = GimbalCommandForDirection(o.nominal, u);
      const GimbalReading b = GimbalCommandForDirection(estimate, u);
      const double da = WrapDeg180(a.az_deg - b.az_deg) * std::cos(DegToRad(el));
      ss += (da * da + (a.el_deg - b.el_deg) * (a.el_deg - b.el_deg)) * 3600 * 3600;
      ++n;
    }
  }
  return std::sqrt(ss / n);
}

double SimulatedPointingError(const std::vector<PlanTarget>& design, const PlanOptions& o,
                              std::mt19937_64* rng) {
  std::vector<double> errors;
  for (int k = 0; k < 20; ++k) {
    try {
      RefineResult r;
      RefineSummary s;
      Refine(FitOptions(o), Observe(design, o, rng), &r, &s);
      errors.push_back(PointingError(r.calibration, o));
    } catch (const Error&) {
      errors.push_back(1e9);  // a design that determines nothing
    }
  }
  std::sort(errors.begin(), errors.end());
  return errors[errors.size() / 2];
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(Plan, SelectedTwelveBeatRandomTwelve) {
  std::mt19937_64 rng(5);
  PlanOptions o = GroundSurveyOptions();
  const std::vector<PlanTarget> candidates = RandomGroundTargets(200, &rng);
  const std::vector<int> chosen = SelectTargets(candidates, 12, o);
  ASSERT_EQ(chosen.size(), 12u);
  std::vector<PlanTarget> design;
  for (int i : chosen) design.push_back(candidates[i]);
  const double predicted = PredictSurvey(design, o).worst_pointing_arcsec;
  const double simulated = SimulatedPointingError(design, o, &rng);
  std::vector<double> random_predicted, random_simulated;
  for (int k = 0; k < 50; ++k) {
    std::vector<PlanTarget> pick = candidates;
    std::shuffle(pick.begin(), pick.end(), rng);
    pick.resize(12);
    random_predicted.push_back(PredictSurvey(pick, o).worst_pointing_arcsec);
    random_simulated.push_back(SimulatedPointingError(pick, o, &rng));
  }
  EXPECT_LT(predicted, Median(random_predicted));
  EXPECT_LT(simulated, Median(random_simulated));
  // D-optimality is an option too, and also better than chance on the predicted error.
  o.criterion = DesignCriterion::kDOptimal;
  std::vector<PlanTarget> d_design;
  for (int i : SelectTargets(candidates, 12, o)) d_design.push_back(candidates[i]);
  o.criterion = DesignCriterion::kWorstPointing;
  EXPECT_LT(PredictSurvey(d_design, o).worst_pointing_arcsec, Median(random_predicted));
}

TEST(Plan, UndeterminedDesignsAreSaidSo) {
  PlanOptions o;
  o.nominal = Truth();
  o.sigmas.use_ranges = false;
  // Directions only: the translation has no effect on them; at directions it is held, at
  // targets at a range it is undetermined.
  const std::vector<PlanTarget> stars =
      SkyGridTargets(45, {10, 40, 70}, AzimuthConvention::kNorthClockwise);
  const PlanResult r = PredictSurvey(stars, o);
  EXPECT_TRUE(r.determined());
  EXPECT_EQ(r.num_parameters, 4);
  EXPECT_FALSE(r.sigmas[kTx].sigma.value.has_value());
  EXPECT_EQ(r.sigmas[kTx].sigma.reason, "held: no effect on directions");
  EXPECT_TRUE(r.sigmas[kYaw].sigma.value.has_value());
  o.map_range = 1000;
  const PlanResult at_range = PredictSurvey(stars, o);
  EXPECT_FALSE(at_range.determined());
  EXPECT_EQ(at_range.undetermined.size(), 3u);
  // Stars at a single elevation: TF (cos E) can hardly be told from the pitch offset (only the
  // second-order terms of the rigorous model separate them): its predicted sigma explodes.
  o.map_range = 0;
  std::string error;
  ASSERT_TRUE(ParseTermList("TF", &o.terms, &error));
  const PlanResult three = PredictSurvey(stars, o);
  const PlanResult one =
      PredictSurvey(SkyGridTargets(45, {30}, AzimuthConvention::kNorthClockwise), o);
  const int tf = kNumParameters;  // the first term
  ASSERT_TRUE(three.sigmas[tf].sigma.value.has_value());
  EXPECT_TRUE(!one.sigmas[tf].sigma.value ||
              *one.sigmas[tf].sigma.value > 50 * *three.sigmas[tf].sigma.value);
  EXPECT_THROW(SelectTargets({}, 1, o), Error);
}

}  // namespace
}  // namespace eocal

#include <fstream>
#include <sstream>

#include "test_support.h"

namespace eocal {
namespace {

TEST(Plan, ThroughTheCliSelectsTargetsThatApplyTurnsIntoCommands) {
  const std::string dir = eocal_test::TempDir();
  const auto r = eocal_test::RunEocal(
      "plan --grid_az_step_deg=30 --grid_el_deg=0,10,30 --grid_range_m=500,2000 "
      "--sigma_range_m=0.3 --select=10 --output=" +
      dir + "/sel.csv --report=" + dir + "/p.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("all candidates: 72 targets, 7 of 7 parameters determined"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("selected by worst_pointing: 10 targets"), std::string::npos);
  const std::vector<PlanTarget> sel =
      ReadPlanTargets(dir + "/sel.csv", AzimuthConvention::kNorthClockwise);
  EXPECT_EQ(sel.size(), 10u);
  ASSERT_EQ(eocal_test::RunEocal("simulate --num_targets=20 --output=" + dir + "/s.csv " +
                                 "--truth_output=" + dir + "/t.json")
                .exit_code,
            0);
  const auto a =
      eocal_test::RunEocal("apply --calibration=" + dir + "/t.json --input=" + dir + "/sel.csv");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_EQ(std::count(a.output.begin(), a.output.end(), '\n'), 11);  // header + 10 commands
  // Usage errors: no candidates, --output without --select, a bad criterion.
  EXPECT_EQ(eocal_test::RunEocal("plan").exit_code, 2);
  EXPECT_EQ(
      eocal_test::RunEocal("plan --grid_az_step_deg=30 --grid_el_deg=5 --output=x.csv").exit_code,
      2);
  EXPECT_EQ(eocal_test::RunEocal("plan --grid_az_step_deg=30 --grid_el_deg=5 --select=3 "
                                 "--criterion=best")
                .exit_code,
            2);
  // A grid flag with --candidates would be ignored; a grid without its azimuth step is incomplete.
  const auto both =
      eocal_test::RunEocal("plan --candidates=" + dir + "/sel.csv --grid_range_m=100");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.output.find("--candidates and a generated grid"), std::string::npos);
  const auto no_step = eocal_test::RunEocal("plan --grid_el_deg=5,30");
  EXPECT_EQ(no_step.exit_code, 2);
  EXPECT_NE(no_step.output.find("needs --grid_az_step_deg"), std::string::npos);
  // A malformed candidates file: its line and column.
  eocal_test::WriteText(dir + "/bad.csv", "id,ref_az_deg,ref_el_deg\nA,10,5\nB,x,5\n");
  const auto bad = eocal_test::RunEocal("plan --candidates=" + dir + "/bad.csv");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("bad.csv:3:3"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace eocal
