// The eocal program from outside: flags, outputs, exit codes and messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "test_support.h"

namespace {

using ::eocal_test::DataPath;
using ::eocal_test::FileExists;
using ::eocal_test::RunEocal;
using ::testing::HasSubstr;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(Cli, HelpListsSubcommandsAndFlags) {
  const auto overview = RunEocal("help");
  EXPECT_EQ(overview.exit_code, 0);
  EXPECT_THAT(overview.output, HasSubstr("calibrate"));
  const auto help = RunEocal("calibrate --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* flag : {"--observations", "--output", "--method", "--azimuth", "--station",
                           "--paper_tolerance_deg", "--paper_max_iterations"}) {
    EXPECT_THAT(help.output, HasSubstr(flag));
  }
  EXPECT_EQ(RunEocal("help calibrate").output, help.output);
  EXPECT_NE(RunEocal("frobnicate").exit_code, 0);
}

TEST(Cli, PaperMethodOnThePaperExample) {
  const std::string out = eocal_test::TempDir() + "/cal.json";
  const auto r =
      RunEocal("calibrate --observations=" + DataPath("paper_example.csv") +
               " --azimuth=x_ccw --method=paper --paper_tolerance_deg=1e-10 --output=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(out);
  EXPECT_EQ(j["method"], "paper");
  EXPECT_EQ(j["azimuth_convention"], "x_ccw");
  EXPECT_NEAR(j["euler_xyz_deg"]["roll"].get<double>(), -0.3455606, 1e-7);
  EXPECT_NEAR(j["euler_xyz_deg"]["pitch"].get<double>(), -0.5390615, 1e-7);
  EXPECT_NEAR(j["euler_xyz_deg"]["yaw"].get<double>(), -5.9966290, 1e-7);
  EXPECT_NEAR(j["inverse_euler_xyz_deg"]["roll"].get<double>(), 0.4, 1e-7);
  EXPECT_NEAR(j["translation"][0].get<double>(), -0.1, 1e-7);
  EXPECT_NEAR(j["translation"][1].get<double>(), -0.2, 1e-7);
  EXPECT_NEAR(j["translation"][2].get<double>(), -0.3, 1e-7);
  EXPECT_NEAR(j["pitch_offset_deg"].get<double>(), -0.3, 1e-7);
  EXPECT_EQ(j["num_observations"], 3);
  EXPECT_EQ(j["converged"], true);
  EXPECT_GT(j["iterations"].size(), 10u);
  ASSERT_EQ(j["residuals"].size(), 3u);
  EXPECT_EQ(j["residuals"][0]["id"], "P1");
  EXPECT_LT(std::abs(j["residuals"][0]["az_deg"].get<double>()), 1e-8);
}

TEST(Cli, SvdMethodWritesTheClosedForm) {
  const std::string out = eocal_test::TempDir() + "/cal.json";
  const auto r = RunEocal("calibrate --observations=" + DataPath("paper_example.csv") +
                          " --azimuth=x_ccw --method=svd --output=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(out);
  EXPECT_EQ(j["method"], "svd");
  EXPECT_EQ(j["pitch_offset_deg"], 0.0);
  // Without the offset the fit leaves residuals of a few hundredths of a degree.
  EXPECT_GT(j["rms_el_deg"].get<double>(), 0.01);
}

TEST(Cli, Table1ReportsNonConvergencePlainly) {
  const std::string out = eocal_test::TempDir() + "/cal.json";
  const auto r =
      RunEocal("calibrate --observations=" + DataPath("paper_table1.csv") +
               " --azimuth=x_ccw --method=paper --paper_max_iterations=300 --output=" + out);
  // Written for inspection, with the verdict, and exit status 4 (not usable).
  ASSERT_EQ(r.exit_code, 4) << r.output;
  EXPECT_THAT(r.output, HasSubstr("NOT converged"));
  EXPECT_THAT(r.output, HasSubstr("verdict       NOT USABLE"));
  EXPECT_EQ(ReadJson(out)["converged"], false);
  EXPECT_EQ(ReadJson(out)["usable"], false);
}

TEST(Cli, BadInputFailsWithLocationAndWritesNothing) {
  const std::string dir = eocal_test::TempDir();
  const std::string csv = dir + "/bad.csv";
  eocal_test::WriteText(
      csv, "id,gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\nA,1,2,3,4\nB,1,x,3,4\n");
  const std::string out = dir + "/cal.json";
  const auto r = RunEocal("calibrate --observations=" + csv + " --output=" + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr(csv + ":3:5:"));
  EXPECT_THAT(r.output, HasSubstr("'x' is not a number"));
  EXPECT_FALSE(FileExists(out));
}

TEST(Cli, DegenerateSurveyFailsClearly) {
  const std::string dir = eocal_test::TempDir();
  const std::string csv = dir + "/two.csv";
  eocal_test::WriteText(
      csv,
      "gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,ref_range_m\n1,2,3,4,5\n10,20,30,40,50\n");
  const std::string out = dir + "/cal.json";
  const auto r = RunEocal("calibrate --method=svd --observations=" + csv + " --output=" + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("at least 3"));
  EXPECT_FALSE(FileExists(out));
}

TEST(Cli, GeodeticColumnsNeedStation) {
  const std::string dir = eocal_test::TempDir();
  const std::string csv = dir + "/geo.csv";
  eocal_test::WriteText(
      csv, "gimbal_az_deg,gimbal_el_deg,ref_lat_deg,ref_lon_deg,ref_h_m\n1,2,34.1,108,400\n");
  const auto r = RunEocal("calibrate --observations=" + csv);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--station"));
  EXPECT_THAT(r.output, HasSubstr(csv + ":1:"));
  const auto bad_station = RunEocal("calibrate --observations=" + csv + " --station=100,0,0");
  EXPECT_NE(bad_station.exit_code, 0);
  EXPECT_THAT(bad_station.output, HasSubstr("latitude"));
}

TEST(Cli, InvalidFlagValuesAreRejected) {
  const std::string csv = DataPath("paper_example.csv");
  EXPECT_NE(RunEocal("calibrate --observations=" + csv + " --method=magic").exit_code, 0);
  EXPECT_NE(RunEocal("calibrate --observations=" + csv + " --azimuth=south").exit_code, 0);
  EXPECT_NE(RunEocal("calibrate --observations=" + csv + " --no_such_flag=1").exit_code, 0);
  EXPECT_NE(RunEocal("calibrate").exit_code, 0);
  EXPECT_NE(RunEocal("calibrate --observations=" + csv + " stray").exit_code, 0);
}

}  // namespace

namespace {

TEST(Cli, CeresIsTheDefaultAndWritesSigmaAndResiduals) {
  const std::string dir = eocal_test::TempDir();
  const auto sim =
      RunEocal("simulate --num_targets=300 --outlier_fraction=0.15 --seed=3 --output=" + dir +
               "/survey.csv --truth_output=" + dir + "/truth.json");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const auto r = RunEocal("calibrate --observations=" + dir +
                          "/survey.csv --sigma_range_m=0.3 --output=" + dir + "/cal.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json cal = ReadJson(dir + "/cal.json");
  const nlohmann::json truth = ReadJson(dir + "/truth.json");
  EXPECT_EQ(cal["method"], "ceres");
  EXPECT_EQ(truth["method"], "truth");
  ASSERT_TRUE(cal["sigma"].is_object());
  // Recovered at the noise level, with honest sigmas.
  auto check = [&](double est, double tru, double sigma, const char* what) {
    EXPECT_LT(std::abs(est - tru), 4.0 * sigma) << what;
    EXPECT_LT(sigma, 0.01) << what;
  };
  for (const char* k : {"roll", "pitch", "yaw"}) {
    check(cal["euler_xyz_deg"][k].get<double>(), truth["euler_xyz_deg"][k].get<double>(),
          cal["sigma"][std::string(k) + "_deg"].get<double>(), k);
  }
  const char* tk[3] = {"tx", "ty", "tz"};
  for (int i = 0; i < 3; ++i)
    check(cal["translation"][i].get<double>(), truth["translation"][i].get<double>(),
          cal["sigma"][tk[i]].get<double>(), tk[i]);
  check(cal["pitch_offset_deg"].get<double>(), truth["pitch_offset_deg"].get<double>(),
        cal["sigma"]["pitch_offset_deg"].get<double>(), "d");
  ASSERT_EQ(cal["residuals"].size(), 300u);
  int outliers = 0;
  for (const auto& res : cal["residuals"]) outliers += res["outlier"].get<bool>();
  EXPECT_GT(outliers, 30);
  EXPECT_LT(outliers, 60);
  EXPECT_EQ(cal["identifiability"]["determined"], true);
  EXPECT_EQ(cal["covariance"]["matrix"].size(), 7u);
}

TEST(Cli, CeresWithoutRangesOnThePaperExampleSaysWhatIsUndetermined) {
  const std::string out = eocal_test::TempDir() + "/cal.json";
  const auto r = RunEocal("calibrate --observations=" + DataPath("paper_example.csv") +
                          " --azimuth=x_ccw --use_ranges=false --output=" + out);
  ASSERT_EQ(r.exit_code, 4) << r.output;  // rank deficient: not usable
  EXPECT_THAT(r.output, HasSubstr("undetermined"));
  EXPECT_THAT(r.output, HasSubstr("rank deficient"));
  const nlohmann::json j = ReadJson(out);
  EXPECT_TRUE(j["sigma"]["pitch_offset_deg"].is_null());
  EXPECT_THAT(j["sigma_null_reasons"]["pitch_offset_deg"].get<std::string>(),
              HasSubstr("not determined"));
  EXPECT_EQ(j["identifiability"]["determined"], false);
  EXPECT_EQ(j["identifiability"]["rank"], 6);
}

TEST(Cli, FixHoldsParametersAndRejectsUnknownNames) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=40 --output=" + dir + "/s.csv").exit_code, 0);
  const auto r = RunEocal("calibrate --observations=" + dir +
                          "/s.csv --fix=translation --output=" + dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(dir + "/c.json");
  EXPECT_TRUE(j["sigma"]["tx"].is_null());
  EXPECT_EQ(j["sigma_null_reasons"]["tx"], "held fixed");
  const auto bad = RunEocal("calibrate --observations=" + dir + "/s.csv --fix=wobble");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("wobble"));
}

TEST(Cli, SimulateIsReproducibleAndRoundTripsGeodetic) {
  const std::string dir = eocal_test::TempDir();
  const std::string common = "simulate --num_targets=25 --seed=9 --station=34.2,108.9,450 ";
  ASSERT_EQ(RunEocal(common + "--output=" + dir + "/a.csv").exit_code, 0);
  ASSERT_EQ(RunEocal(common + "--output=" + dir + "/b.csv").exit_code, 0);
  std::ifstream a(dir + "/a.csv"), b(dir + "/b.csv");
  const std::string ta((std::istreambuf_iterator<char>(a)), {}),
      tb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(ta, tb);
  EXPECT_THAT(ta, HasSubstr("ref_lat_deg"));
  // The geodetic and local forms of the same survey give the same calibration.
  ASSERT_EQ(RunEocal("simulate --num_targets=25 --seed=9 --output=" + dir + "/local.csv").exit_code,
            0);
  ASSERT_EQ(RunEocal("calibrate --observations=" + dir +
                     "/a.csv --station=34.2,108.9,450 --output=" + dir + "/g.json")
                .exit_code,
            0);
  ASSERT_EQ(RunEocal("calibrate --observations=" + dir + "/local.csv --output=" + dir + "/l.json")
                .exit_code,
            0);
  const nlohmann::json g = ReadJson(dir + "/g.json"), l = ReadJson(dir + "/l.json");
  for (const char* k : {"roll", "pitch", "yaw"})
    EXPECT_NEAR(g["euler_xyz_deg"][k].get<double>(), l["euler_xyz_deg"][k].get<double>(), 1e-7)
        << k;
  EXPECT_NEAR(g["pitch_offset_deg"].get<double>(), l["pitch_offset_deg"].get<double>(), 1e-7);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(g["translation"][i].get<double>(), l["translation"][i].get<double>(), 1e-4);
}

// The numbers of the row of `table` whose label is `label` (one per method column).
std::vector<double> TableRow(const std::string& table, const std::string& label) {
  std::istringstream in(table);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(label, 0) != 0 || line.size() <= label.size() || line[label.size()] != ' ')
      continue;
    std::istringstream values(line.substr(label.size()));
    std::vector<double> out;
    double v;
    while (values >> v) out.push_back(v);
    return out;
  }
  return {};
}

TEST(Cli, CompareShowsTheThreeMethodsAndTheirErrors) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=60 --output=" + dir + "/s.csv --truth_output=" + dir +
                     "/t.json")
                .exit_code,
            0);
  const auto r = RunEocal("compare --observations=" + dir + "/s.csv --truth=" + dir + "/t.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json truth = ReadJson(dir + "/t.json");
  const double truth_values[7] = {truth["euler_xyz_deg"]["roll"], truth["euler_xyz_deg"]["pitch"],
                                  truth["euler_xyz_deg"]["yaw"],  truth["translation"][0],
                                  truth["translation"][1],        truth["translation"][2],
                                  truth["pitch_offset_deg"]};
  const char* rows[7] = {"roll (deg)", "pitch (deg)", "yaw (deg)",         "tx (m)",
                         "ty (m)",     "tz (m)",      "pitch_offset (deg)"};
  const char* error_rows[7] = {
      "  roll (arcsec)", "  pitch (arcsec)", "  yaw (arcsec)",         "  tx (m)",
      "  ty (m)",        "  tz (m)",         "  pitch_offset (arcsec)"};
  for (int k = 0; k < 7; ++k) {
    const std::vector<double> value = TableRow(r.output, rows[k]);
    const std::vector<double> error = TableRow(r.output, error_rows[k]);
    ASSERT_EQ(value.size(), 3u) << rows[k] << "\n" << r.output;
    ASSERT_EQ(error.size(), 3u) << error_rows[k];
    const double unit = (k <= 2 || k == 6) ? 3600.0 : 1.0;
    for (int m = 0; m < 3; ++m)  // the error row is the estimate minus the truth
      EXPECT_NEAR(error[m], (value[m] - truth_values[k]) * unit, 1e-3 * unit) << rows[k] << m;
    // The refinement recovers the simulated truth (5 arcsec noise, 60 targets).
    EXPECT_LT(std::abs(value[2] - truth_values[k]) * unit, k <= 2 || k == 6 ? 10.0 : 0.05)
        << rows[k];
  }
  EXPECT_EQ(TableRow(r.output, rows[6])[0], 0.0);  // svd does not estimate d
  // The least-squares cost is smallest for the refinement, which minimises it.
  const std::vector<double> cost = TableRow(r.output, "cost (LS, all obs)");
  ASSERT_EQ(cost.size(), 3u);
  EXPECT_LT(cost[2], cost[0]);
  EXPECT_LT(cost[2], cost[1]);
  // The sky RMS of the refinement is near the simulated 5 arcsec per axis (sqrt 2 on the sky).
  EXPECT_NEAR(TableRow(r.output, "sky rms (arcsec)")[2], 5.0 * std::sqrt(2.0), 2.0);
}

TEST(Cli, RangeTermsThroughEveryOutput) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=300 --rc_m=0.8 --rs_ppm=60 --range_noise_m=0.05 "
                     "--output=" +
                     dir + "/s.csv")
                .exit_code,
            0);
  const auto r = RunEocal("calibrate --observations=" + dir +
                          "/s.csv --terms=RC,RS --sigma_range_m=0.05 --tpoint_output=" + dir +
                          "/x.mod --output=" + dir + "/x.json --report=" + dir + "/x.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr(" m  +- "));
  EXPECT_THAT(r.output, HasSubstr(" ppm  +- "));
  const nlohmann::json j = ReadJson(dir + "/x.json");
  const double rc = j["terms"]["RC"]["value_m"], rs = j["terms"]["RS"]["value_ppm"];
  const double rc_sigma = j["terms"]["RC"]["sigma_m"], rs_sigma = j["terms"]["RS"]["sigma_ppm"];
  EXPECT_NEAR(rc, 0.8, 4 * rc_sigma);
  EXPECT_NEAR(rs, 60.0, 4 * rs_sigma);
  EXPECT_FALSE(j["terms"].contains("CA"));  // only the fitted terms
  // The term list carries RC and RS with the same values and sigmas, and says what they are.
  std::ifstream mod(dir + "/x.mod");
  std::stringstream text;
  text << mod.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("RS in ppm"));
  // A TPOINT model has no sensor offset: the list and a warning say it is left out.
  const nlohmann::json& t = j["translation"];
  char offset[160];
  std::snprintf(offset, sizeof(offset), "T = (%.6g, %.6g, %.6g)", t[0].get<double>(),
                t[1].get<double>(), t[2].get<double>());
  EXPECT_THAT(text.str().substr(0, text.str().find('\n')),
              HasSubstr(std::string("without the sensor offset ") + offset));
  EXPECT_THAT(r.output,
              HasSubstr("warning: the term list (--tpoint_output) leaves out the sensor"));
  // Sigmas in the term list are TPOINT's: eocal's x sqrt(redundancy / observations in the fit).
  const double factor = std::sqrt(
      j["refinement"]["redundancy"].get<double>() /
      (j["num_observations"].get<double>() - j["refinement"]["num_outliers"].get<double>()));
  EXPECT_NEAR(TableRow(text.str(), "  RC")[0], rc, 1e-4);
  EXPECT_NEAR(TableRow(text.str(), "  RC")[1], rc_sigma * factor, 1e-5);
  EXPECT_NEAR(TableRow(text.str(), "  RS")[0], rs, 1e-4);
  EXPECT_NEAR(TableRow(text.str(), "  RS")[1], rs_sigma * factor, 1e-4);
  // The report's terms table.
  std::ifstream html(dir + "/x.html");
  std::stringstream page;
  page << html.rdbuf();
  EXPECT_THAT(page.str(), HasSubstr("<td class=\"l\">RS</td>"));
  EXPECT_THAT(page.str(), HasSubstr("<td>ppm</td>"));
}

TEST(Cli, AxisTermsThroughEveryOutput) {
  const std::string dir = eocal_test::TempDir();
  const auto r = RunEocal("calibrate --observations=" + DataPath("mmt/k_and_e.dat") +
                          " --tpoint_south_zero --terms=CA,NPAE,TF,TX --loss=none --output=" + dir +
                          "/m.json --tpoint_output=" + dir + "/m.mod --report=" + dir + "/m.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(dir + "/m.json");
  std::ifstream mod(dir + "/m.mod");
  std::stringstream text;
  text << mod.rdbuf();
  std::ifstream html(dir + "/m.html");
  std::stringstream page;
  page << html.rdbuf();
  for (const char* term : {"CA", "NPAE", "TF", "TX"}) {
    const double value = j["terms"][term]["value_arcsec"], sigma = j["terms"][term]["sigma_arcsec"];
    EXPECT_GT(sigma, 0.0) << term;
    // The list is in the file's S=0 convention: CA and NPAE change sign, TF and TX do not.
    const double sign = (std::string(term) == "CA" || std::string(term) == "NPAE") ? -1.0 : 1.0;
    EXPECT_NEAR(TableRow(text.str(), std::string("  ") + term)[0], sign * value, 1e-4) << term;
    EXPECT_THAT(r.output, HasSubstr(std::string(term) + " ")) << term;
    EXPECT_THAT(page.str(), HasSubstr(std::string("<td class=\"l\">") + term + "</td>")) << term;
  }
  EXPECT_FALSE(j["terms"].contains("RC"));
  EXPECT_THAT(page.str(), HasSubstr("<td>arcsec</td>"));
}

TEST(Cli, FixAndTermsShareOneVocabulary) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=80 --output=" + dir + "/s.csv").exit_code, 0);
  // Lower-case term names work in both flags; fixing an unfitted term is an error.
  const auto ok = RunEocal("calibrate --observations=" + dir + "/s.csv --terms=rc --fix=rc");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_THAT(ok.output, HasSubstr("RC"));
  const auto bad = RunEocal("calibrate --observations=" + dir + "/s.csv --fix=CA");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("not fitted"));
  const auto unknown = RunEocal("calibrate --observations=" + dir + "/s.csv --fix=bogus");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_THAT(unknown.output, HasSubstr("rotation, translation, tx, ty, tz, pitch_offset, CA"));
}

}  // namespace

namespace {

TEST(Cli, ApplyLocatesAndPointsWithSigmasAndRejectsBadCalibrations) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=80 --output=" + dir + "/s.csv").exit_code, 0);
  ASSERT_EQ(RunEocal("calibrate --observations=" + dir + "/s.csv --output=" + dir + "/cal.json")
                .exit_code,
            0);
  eocal_test::WriteText(dir + "/read.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nR1,45,10,2000\n");
  const auto loc = RunEocal("apply --calibration=" + dir + "/cal.json --input=" + dir +
                            "/read.csv --station=34.2,108.9,450 --output=" + dir + "/loc.csv");
  ASSERT_EQ(loc.exit_code, 0) << loc.output;
  EXPECT_THAT(loc.output, HasSubstr("with one-sigma"));
  std::ifstream in(dir + "/loc.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header,
            "id,east_m,north_m,up_m,lat_deg,lon_deg,h_m,sigma_east_m,sigma_north_m,sigma_up_m");
  EXPECT_EQ(row.rfind("R1,", 0), 0u);
  // Guidance to the same WGS84 point gives back the reading.
  std::vector<std::string> cells;
  std::stringstream ss(row);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  eocal_test::WriteText(dir + "/tgt.csv", "id,target_lat_deg,target_lon_deg,target_h_m\nR1," +
                                              cells[4] + "," + cells[5] + "," + cells[6] + "\n");
  const auto point = RunEocal("apply --calibration=" + dir + "/cal.json --input=" + dir +
                              "/tgt.csv --station=34.2,108.9,450");
  ASSERT_EQ(point.exit_code, 0) << point.output;
  // (Within the precision of the printed WGS84 position: a nanodegree and a millimetre.)
  const size_t at = point.output.find("\nR1,");
  ASSERT_NE(at, std::string::npos) << point.output;
  double az = 0.0, el = 0.0;
  ASSERT_EQ(std::sscanf(point.output.c_str() + at + 4, "%lf,%lf", &az, &el), 2);
  EXPECT_NEAR(az, 45.0, 1e-5);
  EXPECT_NEAR(el, 10.0, 1e-5);
  // A malformed calibration: line and column, non-zero exit, no output.
  eocal_test::WriteText(dir + "/bad.json",
                        "{\n  \"format\": \"eocal-calibration-1\",\n  oops\n}\n");
  const auto bad = RunEocal("apply --calibration=" + dir + "/bad.json --input=" + dir +
                            "/read.csv --output=" + dir + "/never.csv");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("bad.json:3:"));
  EXPECT_FALSE(FileExists(dir + "/never.csv"));
}

}  // namespace

namespace {

TEST(Cli, CalibrateWritesTheReport) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=60 --outlier_fraction=0.1 --output=" + dir + "/s.csv")
                .exit_code,
            0);
  const auto r = RunEocal("calibrate --observations=" + dir + "/s.csv --report=" + dir + "/r.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir + "/r.html");
  const std::string html((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(html, HasSubstr("</html>"));
  EXPECT_THAT(html, HasSubstr("paper's flow: RMS per pass"));
  // A failing run writes no report.
  const auto bad =
      RunEocal("calibrate --observations=" + dir + "/missing.csv --report=" + dir + "/none.html");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_FALSE(FileExists(dir + "/none.html"));
}

}  // namespace

namespace {

TEST(Cli, TpointRunWithTermsWritesTheTermsKey) {
  const std::string out = eocal_test::TempDir() + "/mmt.json";
  const auto r = RunEocal("calibrate --observations=" + DataPath("mmt/k_and_e.dat") +
                          " --tpoint_south_zero --terms=CA,NPAE,TF,TX --loss=none --output=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(out);
  ASSERT_TRUE(j.contains("terms"));
  EXPECT_NEAR(j["terms"]["TF"]["value_arcsec"].get<double>(), 21.4118, 0.05);
  EXPECT_TRUE(j["terms"]["CA"]["sigma_arcsec"].is_number());
  EXPECT_NEAR(j["sky_rms_arcsec"].get<double>(), 0.93, 0.01);
  EXPECT_TRUE(j["sigma"]["tx"].is_null());  // stars: no translation
  const auto bad =
      RunEocal("calibrate --observations=" + DataPath("mmt/k_and_e.dat") + " --terms=IA");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("already one of the 7 parameters"));
  const auto xccw = RunEocal("calibrate --observations=" + DataPath("paper_example.csv") +
                             " --azimuth=x_ccw --terms=CA");
  EXPECT_NE(xccw.exit_code, 0);
  EXPECT_THAT(xccw.output, HasSubstr("north_cw"));
}

}  // namespace

namespace {

// --target_sigma_m writes the survey error it adds as ref_sigma_m; calibrate takes it (its global
// test accepts), and the same file without the column is rejected by the global test.
TEST(Cli, SimulatedSurveySigmasAreDeclaredAndTakenByCalibrate) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=120 --min_range_m=100 --max_range_m=1500 "
                     "--angle_noise_arcsec=2 --range_noise_m=0.005 --target_sigma_m=0.03 "
                     "--seed=4 --output=" +
                     dir + "/s.csv")
                .exit_code,
            0);
  const std::string text = eocal_test::ReadText(dir + "/s.csv");
  const size_t header = text.find("id,");
  ASSERT_NE(header, std::string::npos);
  EXPECT_EQ(text.substr(header, text.find('\n', header) - header),
            "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,ref_az_deg,ref_el_deg,ref_range_m,"
            "weight,ref_sigma_m");
  EXPECT_NE(text.find(",1,0.03\n"), std::string::npos);
  // The same survey without its last column: the targets taken as exact.
  std::string exact;
  for (size_t pos = 0; pos < text.size();) {
    const size_t nl = text.find('\n', pos);
    std::string line = text.substr(pos, nl - pos);
    if (!line.empty() && line[0] != '#') line = line.substr(0, line.rfind(','));
    exact += line + "\n";
    pos = nl + 1;
  }
  eocal_test::WriteText(dir + "/exact.csv", exact);
  for (const std::string name : {"s", "exact"}) {
    const auto r =
        RunEocal("calibrate --observations=" + dir + "/" + name +
                 ".csv --loss=none --sigma_arcsec=2 --sigma_range_m=0.005 --output=" + dir + "/" +
                 name + ".json");
    // Taken as exact, the survey's error is 7 times the a priori sigmas: not usable (exit 4).
    ASSERT_EQ(r.exit_code, name == "s" ? 0 : 4) << r.output;
    EXPECT_EQ(ReadJson(dir + "/" + name + ".json")["refinement"]["global_test"]["accepted"],
              name == "s")
        << name;
  }
}

TEST(Cli, SimulateWithTermsThenCalibrateRecoversThem) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(
      RunEocal("simulate --num_targets=300 --min_el_deg=5 --max_el_deg=80 --angle_noise_arcsec=2 "
               "--range_noise_m=0.05 --ca_arcsec=20 --npae_arcsec=-10 --tf_arcsec=8 --tx_arcsec=3 "
               "--output=" +
               dir + "/s.csv --truth_output=" + dir + "/t.json")
          .exit_code,
      0);
  const nlohmann::json truth = ReadJson(dir + "/t.json");
  EXPECT_EQ(truth["terms"]["CA"]["value_arcsec"], 20.0);
  const auto r = RunEocal("calibrate --observations=" + dir +
                          "/s.csv --terms=CA,NPAE,TF,TX --sigma_arcsec=2 "
                          "--sigma_range_m=0.05 --output=" +
                          dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json cal = ReadJson(dir + "/c.json");
  for (const char* term : {"CA", "NPAE", "TF", "TX"}) {
    const double est = cal["terms"][term]["value_arcsec"].get<double>();
    const double sigma = cal["terms"][term]["sigma_arcsec"].get<double>();
    EXPECT_LT(std::abs(est - truth["terms"][term]["value_arcsec"].get<double>()), 4 * sigma)
        << term;
  }
  // apply reads the terms back: locate then point returns the reading.
  eocal_test::WriteText(dir + "/read.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nR,77,33,1800\n");
  const auto loc = RunEocal("apply --calibration=" + dir + "/c.json --input=" + dir + "/read.csv");
  ASSERT_EQ(loc.exit_code, 0) << loc.output;
  EXPECT_THAT(loc.output, HasSubstr("R,"));
}

}  // namespace

namespace {

TEST(Cli, TpointTermListIsWrittenAndAppliedBack) {
  const std::string dir = eocal_test::TempDir();
  const auto r =
      RunEocal("calibrate --observations=" + DataPath("mmt/k_and_e.dat") +
               " --tpoint_south_zero --terms=CA,NPAE,TF,TX --loss=none --tpoint_output=" + dir +
               "/mmt.mod --output=" + dir + "/mmt.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir + "/mmt.mod");
  const std::string mod((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(mod, HasSubstr("  IA "));
  EXPECT_THAT(mod, HasSubstr("  TF "));
  EXPECT_THAT(mod, HasSubstr("END"));
  EXPECT_THAT(mod, HasSubstr("[azimuth S=0, E=90]"));
  // Guidance from the term list (azimuths S=0, as its data) and from the JSON (north_cw) agree:
  // A_S0 = 180 - A_north_cw (the list has 1e-4 arcsec precision).
  eocal_test::WriteText(dir + "/t.csv",
                        "id,target_east_m,target_north_m,target_up_m\nA,100,1000,300\n");
  const auto a = RunEocal("apply --calibration=" + dir + "/mmt.mod --input=" + dir + "/t.csv");
  const auto b = RunEocal("apply --calibration=" + dir + "/mmt.json --input=" + dir + "/t.csv");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  double az_s0, el_a, az_n, el_b;
  ASSERT_EQ(std::sscanf(a.output.c_str() + a.output.find("\nA,") + 3, "%lf,%lf", &az_s0, &el_a), 2);
  ASSERT_EQ(std::sscanf(b.output.c_str() + b.output.find("\nA,") + 3, "%lf,%lf", &az_n, &el_b), 2);
  EXPECT_NEAR(az_s0, 180.0 - az_n, 1e-6);
  EXPECT_NEAR(el_a, el_b, 1e-6);
}

}  // namespace

namespace {

// The flags `eocal SUB --help` lists, with their printed defaults.
std::vector<std::pair<std::string, std::string>> HelpFlags(const std::string& sub) {
  std::vector<std::pair<std::string, std::string>> flags;
  std::istringstream in(RunEocal(sub + " --help").output);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("  --", 0) != 0) continue;
    const size_t space = line.find(' ', 4);
    const size_t def = line.find("default ");
    std::string value = line.substr(def + 8, line.size() - def - 9);
    if (value.size() >= 2 && value.front() == '"') value = value.substr(1, value.size() - 2);
    flags.emplace_back(line.substr(4, space - 4), value);
  }
  return flags;
}

// Every subcommand x every flag of the program: a flag of the subcommand works with the default
// its --help prints; any other flag is a usage error (exit 2) naming the flag and the subcommand.
// --evaluation=autodiff, the per-observation formulation, gives the batched estimate (to the
// solver's tolerance) and the same sigmas; a value it does not know and a closed form are usage
// errors.
TEST(Cli, EvaluationAutodiffGivesTheBatchedEstimate) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(
      RunEocal("simulate --num_targets=200 --outlier_fraction=0.05 --output=" + dir + "/s.csv")
          .exit_code,
      0);
  const std::string calibrate = "calibrate --observations=" + dir + "/s.csv --residuals=false";
  ASSERT_EQ(RunEocal(calibrate + " --output=" + dir + "/b.json").exit_code, 0);
  const auto r = RunEocal(calibrate + " --evaluation=autodiff --output=" + dir + "/a.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json b = ReadJson(dir + "/b.json"), a = ReadJson(dir + "/a.json");
  // The estimates within 1e-4 of their sigma, the sigmas to 1e-4 of themselves.
  const char* const sigma_names[7] = {"roll_deg", "pitch_deg", "yaw_deg",         "tx",
                                      "ty",       "tz",        "pitch_offset_deg"};
  for (int k = 0; k < 7; ++k) {
    auto value = [k](const nlohmann::json& j) {
      static const char* const euler[3] = {"roll", "pitch", "yaw"};
      return k < 3   ? j["euler_xyz_deg"][euler[k]].get<double>()
             : k < 6 ? j["translation"][k - 3].get<double>()
                     : j["pitch_offset_deg"].get<double>();
    };
    const double sigma = b["sigma"][sigma_names[k]].get<double>();
    EXPECT_NEAR(value(a), value(b), 1e-4 * sigma) << sigma_names[k];
    EXPECT_NEAR(a["sigma"][sigma_names[k]].get<double>(), sigma, 1e-4 * sigma) << sigma_names[k];
  }
  EXPECT_EQ(a["refinement"]["num_outliers"], b["refinement"]["num_outliers"]);
  EXPECT_EQ(RunEocal(calibrate + " --evaluation=numeric").exit_code, 2);
  EXPECT_EQ(RunEocal(calibrate + " --evaluation=autodiff --method=svd").exit_code, 2);
}

TEST(Cli, EveryFlagOfEverySubcommandWorksOrIsAUsageError) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=30 --output=" + dir + "/s.csv").exit_code, 0);
  ASSERT_EQ(RunEocal("calibrate --observations=" + dir + "/s.csv --output=" + dir + "/cal.json")
                .exit_code,
            0);
  eocal_test::WriteText(dir + "/read.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nR1,45,10,2000\n");
  const std::map<std::string, std::string> base = {
      {"calibrate", "calibrate --observations=" + dir + "/s.csv"},
      {"compare", "compare --observations=" + dir + "/s.csv --paper_max_iterations=20"},
      {"simulate", "simulate --output=" + dir + "/out.csv"},
      {"apply", "apply --calibration=" + dir + "/cal.json --input=" + dir + "/read.csv"}};
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> own;
  std::set<std::string> all;
  for (const auto& [sub, args] : base) {
    own[sub] = HelpFlags(sub);
    ASSERT_FALSE(own[sub].empty()) << sub;
    for (const auto& f : own[sub]) all.insert(f.first);
  }
  // Flags whose default cannot stand alone on these commands (a required value).
  const std::set<std::string> required = {"observations", "output", "calibration", "input"};
  // The paper's flags act in calibrate's default method only through the paper's flow it runs
  // with --initial=paper (or for --report): without it they are a usage error.
  const std::set<std::string> paper = {"paper_tolerance_deg", "paper_max_iterations",
                                       "initial_pitch_offset_deg"};
  const std::set<std::string> site = {"known_fraction", "sightings", "output_dir"};
  for (const auto& [sub, args] : base) {
    std::set<std::string> mine;
    for (const auto& [flag, def] : own[sub]) {
      mine.insert(flag);
      if (required.count(flag)) continue;
      if (args.find(" --" + flag + "=") != std::string::npos) continue;  // given once already
      const std::string given = args + " --" + flag + "='" + def + "'";
      const bool needs_paper_flow = sub == "calibrate" && paper.count(flag);
      // --harmonic_frequency sets terms auto's default candidates: it needs --terms=auto.
      const bool needs_auto = flag == "harmonic_frequency";
      // A site's flags act with --num_trackers only (and the site needs its directory).
      if (sub == "simulate" && site.count(flag)) {
        EXPECT_EQ(RunEocal(given).exit_code, 2) << flag;
        if (flag != "output_dir") {
          const auto r = RunEocal("simulate --num_trackers=1 --output_dir=" + dir + "/site_" +
                                  flag + " --" + flag + "='" + def + "'");
          EXPECT_EQ(r.exit_code, 0) << flag << "\n" << r.output;
        }
        continue;
      }
      const auto r = RunEocal(given + (needs_paper_flow ? " --initial=paper" : "") +
                              (needs_auto ? " --terms=auto" : ""));
      EXPECT_EQ(r.exit_code, 0) << sub << " --" << flag << "=" << def << "\n" << r.output;
      if (needs_paper_flow || needs_auto) {
        EXPECT_EQ(RunEocal(given).exit_code, 2) << flag;
      }
    }
    for (const std::string& flag : all) {
      if (mine.count(flag)) continue;
      const auto r = RunEocal(args + " --" + flag + "=1");
      EXPECT_EQ(r.exit_code, 2) << sub << " --" << flag;
      EXPECT_THAT(r.output, HasSubstr("--" + flag + " is not a flag of `eocal " + sub + "`"));
    }
  }
  // Defaults print as written.
  for (const auto& [flag, def] : own["calibrate"])
    EXPECT_EQ(def.find("0000000"), std::string::npos) << flag << " default " << def;
}

}  // namespace

namespace {

TEST(Cli, CompareWritesAMachineReadableComparison) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=80 --output=" + dir + "/s.csv --truth_output=" + dir +
                     "/t.json")
                .exit_code,
            0);
  const auto r = RunEocal("compare --observations=" + dir + "/s.csv --truth=" + dir +
                          "/t.json --output=" + dir + "/cmp.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = ReadJson(dir + "/cmp.json");
  const nlohmann::json truth = ReadJson(dir + "/t.json");
  EXPECT_EQ(j["format"], "eocal-comparison-1");
  ASSERT_EQ(j["methods"].size(), 3u);
  EXPECT_EQ(j["methods"][0]["method"], "svd");
  EXPECT_EQ(j["methods"][2]["method"], "ceres");
  const nlohmann::json& ceres = j["methods"][2];
  // The error against the truth is the estimate minus the truth, and small for the refinement.
  const double yaw = ceres["parameters"]["yaw_deg"];
  EXPECT_NEAR(ceres["error_vs_truth"]["yaw_deg"].get<double>(),
              yaw - truth["euler_xyz_deg"]["yaw"].get<double>(), 1e-9);
  EXPECT_LT(std::abs(ceres["error_vs_truth"]["yaw_deg"].get<double>()) * 3600, 10.0);
  EXPECT_GT(ceres["sigma"]["pitch_offset_deg"].get<double>(), 0.0);
  EXPECT_FALSE(j["methods"][0].contains("sigma"));  // the closed form has no uncertainty
  // The cost is the one the table prints, and the refinement's is the smallest.
  const std::vector<double> table_cost = TableRow(r.output, "cost (LS, all obs)");
  ASSERT_EQ(table_cost.size(), 3u);
  for (int m = 0; m < 3; ++m)
    EXPECT_NEAR(j["methods"][m]["cost"].get<double>(), table_cost[m],
                1e-5 * std::abs(table_cost[m]) + 1e-9);
  EXPECT_LT(j["methods"][2]["cost"].get<double>(), j["methods"][0]["cost"].get<double>());
}

}  // namespace

namespace {

TEST(Cli, ExcludeMasksAndTheResidualsTableListsThem) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=60 --outlier_fraction=0.05 --output=" + dir + "/s.csv")
                .exit_code,
            0);
  const auto r = RunEocal("calibrate --observations=" + dir +
                          "/s.csv --exclude=S3,S7 --residuals_table=5 --output=" + dir + "/m.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("largest residuals (arcsec"));
  const nlohmann::json j = ReadJson(dir + "/m.json");
  EXPECT_EQ(j["refinement"]["num_masked"], 2);
  int masked = 0;
  for (const auto& res : j["residuals"]) {
    if (!res.contains("masked")) continue;
    ++masked;
    EXPECT_TRUE(res["id"] == "S3" || res["id"] == "S7");
    EXPECT_THAT(r.output, HasSubstr(res["id"].get<std::string>()));
  }
  EXPECT_EQ(masked, 2);
  const auto bad = RunEocal("calibrate --observations=" + dir + "/s.csv --exclude=NOPE");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.output, HasSubstr("no observation has the id 'NOPE'"));
}

}  // namespace

namespace {

// The terminal speaks the report's units: angle sigmas and RMS in arcsec; the pairwise
// correlation warnings are one line (the list is in the JSON); the phase times read in ms.
TEST(Cli, TerminalUnitsCorrelationsAndPhaseTimesAreReadable) {
  const std::string dir = eocal_test::TempDir();
  const auto r = RunEocal("calibrate --observations=" + DataPath("paper_example.csv") +
                          " --azimuth=x_ccw --output=" + dir + "/p.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex("roll +-?[0-9.]+ deg  \\+- [0-9.e-]+ arcsec"));
  EXPECT_THAT(r.output, ::testing::ContainsRegex("rms az [0-9.]+ arcsec, rms el [0-9.]+ arcsec"));
  int lines = 0;
  for (size_t p = r.output.find("strongly correlated"); p != std::string::npos;
       p = r.output.find("strongly correlated", p + 1))
    ++lines;
  EXPECT_EQ(lines, 1) << r.output;
  EXPECT_THAT(r.output, ::testing::ContainsRegex("time \\(ms\\): validation and setup [0-9.]+, "));
  EXPECT_EQ(r.output.find(" s;"), std::string::npos);
  const nlohmann::json j = ReadJson(dir + "/p.json");
  EXPECT_EQ(j["refinement"]["strong_correlations"].size(), 21u);
}

}  // namespace

namespace {

// An output on standard output (--output=-) carries only the file: the command's summary and its
// "wrote" lines go to standard error.
TEST(Cli, StandardOutputCarriesOnlyTheFile) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=40 --output=" + dir + "/s.csv").exit_code, 0);
  const auto json = RunEocal("calibrate --observations=" + dir + "/s.csv --output=- 2>" + dir +
                             "/messages.txt >" + dir + "/cal.json");
  ASSERT_EQ(json.exit_code, 0) << json.output;
  EXPECT_EQ(ReadJson(dir + "/cal.json")["method"], "ceres");
  std::ifstream messages(dir + "/messages.txt");
  std::stringstream text;
  text << messages.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("roll"));  // the summary, on standard error
  eocal_test::WriteText(dir + "/read.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nR1,45,10,2000\n");
  const auto csv = RunEocal("apply --calibration=" + dir + "/cal.json --input=" + dir +
                            "/read.csv --output=- 2>/dev/null");
  ASSERT_EQ(csv.exit_code, 0) << csv.output;
  EXPECT_EQ(csv.output.rfind("id,east_m,", 0), 0u) << csv.output;
  EXPECT_EQ(std::count(csv.output.begin(), csv.output.end(), '\n'), 2) << csv.output;
  // Without an output on standard output the summary stays there.
  const auto file = RunEocal("calibrate --observations=" + dir + "/s.csv --output=" + dir +
                             "/c2.json 2>/dev/null");
  EXPECT_THAT(file.output, HasSubstr("wrote " + dir + "/c2.json"));
}

}  // namespace

namespace eocal {
namespace {

// A diverging paper's flow (ranges 0.1-5 km, 10% blunders) is not a solution: calibrate writes
// it for inspection with "usable": false and its reason, exits 4, and apply refuses it unless
// --allow_unusable; the default refinement of the same survey is usable.
TEST(Cli, AnUnusableCalibrationExitsFourAndApplyRefusesIt) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_targets=300 --min_range_m=100 --max_range_m=5000 "
                     "--outlier_fraction=0.1 --output=" +
                     dir + "/s.csv")
                .exit_code,
            0);
  const auto paper = RunEocal("calibrate --observations=" + dir +
                              "/s.csv --method=paper --output=" + dir + "/paper.json");
  ASSERT_EQ(paper.exit_code, 4) << paper.output;
  EXPECT_THAT(paper.output, HasSubstr("verdict       NOT USABLE"));
  const nlohmann::json j = ReadJson(dir + "/paper.json");
  EXPECT_EQ(j["usable"], false);
  ASSERT_EQ(j["unusable_reasons"].size(), 1u);
  EXPECT_THAT(j["unusable_reasons"][0].get<std::string>(), HasSubstr("diverged"));
  eocal_test::WriteText(dir + "/r.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nA,10,20,500\n");
  const std::string apply = "apply --calibration=" + dir + "/paper.json --input=" + dir +
                            "/r.csv --output=" + dir + "/located.csv";
  const auto refused = RunEocal(apply);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_THAT(refused.output, HasSubstr("marked not usable; diverged"));
  EXPECT_FALSE(FileExists(dir + "/located.csv"));
  EXPECT_EQ(RunEocal(apply + " --allow_unusable").exit_code, 0);
  EXPECT_EQ(RunEocal("calibrate --observations=" + dir + "/s.csv --method=paper --allow_unusable")
                .exit_code,
            0);
  const auto ceres =
      RunEocal("calibrate --observations=" + dir + "/s.csv --output=" + dir + "/ceres.json");
  ASSERT_EQ(ceres.exit_code, 0) << ceres.output;
  EXPECT_THAT(ceres.output, HasSubstr("verdict       usable (predicted pointing error"));
  EXPECT_EQ(ReadJson(dir + "/ceres.json")["usable"], true);
  // The closed form through 10% blunders is pulled by them: the same verdict, another reason.
  const auto svd = RunEocal("calibrate --observations=" + dir + "/s.csv --method=svd");
  EXPECT_EQ(svd.exit_code, 4);
  EXPECT_THAT(svd.output, HasSubstr("blunder-pulled"));
}

// A file without "usable" (eocal before 0.3, or by hand) is usable unless it records that its
// method did not converge.
TEST(Cli, AFileThatRecordsNonConvergenceIsRefusedWithoutTheVerdictKey) {
  const std::string dir = eocal_test::TempDir();
  const auto r = RunEocal("calibrate --observations=" + DataPath("paper_example.csv") +
                          " --azimuth=x_ccw --output=" + dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  nlohmann::json j = ReadJson(dir + "/c.json");
  j.erase("usable");
  j.erase("unusable_reasons");
  eocal_test::WriteText(dir + "/old.json", j.dump());
  eocal_test::WriteText(dir + "/r.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nA,10,20,500\n");
  EXPECT_EQ(
      RunEocal("apply --calibration=" + dir + "/old.json --input=" + dir + "/r.csv").exit_code, 0);
  j["refinement"]["converged"] = false;
  eocal_test::WriteText(dir + "/old.json", j.dump());
  const auto refused =
      RunEocal("apply --calibration=" + dir + "/old.json --input=" + dir + "/r.csv");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_THAT(refused.output, HasSubstr("not converged"));
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// Every flag's help in --help is in sentence case, and a near miss of a flag or a subcommand
// gets "did you mean".
TEST(Cli, HelpIsInSentenceCaseAndTyposGetASuggestion) {
  for (const char* sub : {"calibrate", "compare", "simulate", "apply", "plan", "batch"}) {
    const auto r = RunEocal(std::string(sub) + " --help");
    ASSERT_EQ(r.exit_code, 0);
    std::istringstream lines(r.output);
    std::string line, previous;
    while (std::getline(lines, line)) {
      if (previous.rfind("  --", 0) == 0 && line.size() > 6) {
        EXPECT_FALSE(line[6] >= 'a' && line[6] <= 'z') << sub << ": " << previous << "\n" << line;
      }
      previous = line;
    }
  }
  EXPECT_THAT(RunEocal("simulat --output=x.csv").output, HasSubstr("did you mean simulate?"));
  EXPECT_THAT(RunEocal("help plann").output, HasSubstr("did you mean plan?"));
  EXPECT_THAT(RunEocal("apply --calibraton=x.json").output,
              HasSubstr("did you mean --calibration?"));
  // Far from every name: no suggestion.
  EXPECT_THAT(RunEocal("calibrate --zzzzzzzz=1").output, Not(HasSubstr("did you mean")));
}

}  // namespace
}  // namespace eocal

namespace {

// A simulated 3-tracker site through `eocal adjust`: the three trackers' JSONs (apply reads them),
// targets.csv and network.json; a failed run changes no file.
// A site with gross errors: truth.json names the lines of observations.csv that have one, and
// the outlier flags of a site are usage errors no more.
TEST(Cli, SimulateASiteWithOutliers) {
  const std::string dir = eocal_test::TempDir();
  const auto r = RunEocal(
      "simulate --num_trackers=2 --num_targets=50 --outlier_fraction=0.2 "
      "--outlier_size_deg=0.05 --output_dir=" +
      dir + "/site");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json truth = ReadJson(dir + "/site/truth.json");
  const auto& lines = truth["outlier_lines"];
  EXPECT_GT(lines.size(), 5u);
  EXPECT_LT(lines.size(), 40u);
  for (const auto& line : lines) EXPECT_TRUE(line.get<int>() >= 2 && line.get<int>() <= 101);
  EXPECT_EQ(RunEocal("simulate --num_trackers=2 --outlier_fraction=2 --output_dir=" + dir + "/x")
                .exit_code,
            2);
}

// One tracker's readings of a targets file, each target seen 3 times (`calibrate --targets`):
// the calibration JSON (apply reads it), the adjusted targets and the residuals; every flag that
// would take no effect is a usage error, and a failed run writes nothing.
TEST(Cli, CalibrateWithATargetsFile) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_trackers=1 --num_targets=40 --known_fraction=1 --sightings=3 "
                     "--target_sigma_m=0.02 --angle_noise_arcsec=2 --range_noise_m=0.005 "
                     "--output_dir=" +
                     dir + "/s")
                .exit_code,
            0);
  const std::string inputs = "calibrate --observations=" + dir +
                             "/s/observations.csv --targets=" + dir +
                             "/s/targets.csv --sigma_arcsec=2 --sigma_range_m=0.005";
  const auto r = RunEocal(inputs + " --output=" + dir + "/cal.json --targets_output=" + dir +
                          "/adjusted.csv --residuals_output=" + dir + "/res.csv --report=" + dir +
                          "/report.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string report = eocal_test::ReadText(dir + "/report.html");
  EXPECT_THAT(report, HasSubstr("with the targets of"));
  EXPECT_THAT(report, HasSubstr("The paper's flow was not run"));
  EXPECT_THAT(report, Not(HasSubstr("MDB nan")));  // the readings' reliability is computed
  EXPECT_THAT(r.output, HasSubstr("adjusted with its 40 targets"));
  const nlohmann::json cal = ReadJson(dir + "/cal.json");
  EXPECT_EQ(cal["method"], "network");
  EXPECT_EQ(cal["usable"], true);
  EXPECT_EQ(cal["num_observations"], 120);
  EXPECT_EQ(cal["options"]["sigma_arcsec"], 2.0);
  const nlohmann::json truth = ReadJson(dir + "/s/truth.json");
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    const double value = cal["euler_xyz_deg"][axis];
    const double sigma = cal["sigma"][std::string(axis) + "_deg"];
    const double true_value = truth["trackers"][0]["calibration"]["euler_xyz_deg"][axis];
    EXPECT_LT(std::abs(std::remainder(value - true_value, 360.0)), 4 * sigma) << axis;
  }
  const std::string adjusted = eocal_test::ReadText(dir + "/adjusted.csv");
  EXPECT_EQ(adjusted.substr(0, adjusted.find('\n')),
            "id,known,e_m,n_m,u_m,sigma_e_m,sigma_n_m,sigma_u_m,cov_en_m2,cov_eu_m2,cov_nu_m2,"
            "shift_e_m,shift_n_m,shift_u_m,w,redundancy,mis_surveyed,num_observations");
  EXPECT_EQ(eocal_test::CountOf(adjusted, "\n"), 41);
  EXPECT_EQ(eocal_test::CountOf(eocal_test::ReadText(dir + "/res.csv"), "\n"), 121);
  eocal_test::WriteText(dir + "/r.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nR,10,5,800\n");
  EXPECT_EQ(
      RunEocal("apply --calibration=" + dir + "/cal.json --input=" + dir + "/r.csv").exit_code, 0);
  const std::string bare = inputs.substr(0, inputs.find(" --sigma_arcsec"));
  for (const char* flag :
       {" --terms=auto", " --terms=CA,ACEC", " --method=svd", " --tpoint_output=x.dat", " --fix=tz",
        " --cross_validate=5", " --length_unit=mm"}) {
    const auto usage = RunEocal(bare + flag);
    EXPECT_EQ(usage.exit_code, 2) << flag << usage.output;
    EXPECT_THAT(usage.output, HasSubstr("has no effect with --targets")) << flag;
  }
  EXPECT_EQ(RunEocal("calibrate --observations=" + dir +
                     "/s/observations.csv --targets_output=" + dir + "/t.csv")
                .exit_code,
            2);
  // An output over an input: nothing is written.
  const auto clash = RunEocal(inputs + " --output=" + dir + "/new.json --targets_output=" + dir +
                              "/s/targets.csv");
  EXPECT_EQ(clash.exit_code, 1) << clash.output;
  EXPECT_FALSE(eocal_test::FileExists(dir + "/new.json"));
}

TEST(Cli, AdjustASimulatedSite) {
  const std::string dir = eocal_test::TempDir();
  ASSERT_EQ(RunEocal("simulate --num_trackers=3 --num_targets=45 --target_sigma_m=0.02 "
                     "--angle_noise_arcsec=2 --range_noise_m=0.005 --min_range_m=100 "
                     "--max_range_m=1500 --output_dir=" +
                     dir + "/site")
                .exit_code,
            0);
  const std::string inputs = "adjust --observations=" + dir +
                             "/site/observations.csv --targets=" + dir +
                             "/site/targets.csv --trackers=" + dir + "/site/trackers.csv";
  // A failed run changes no file: the directories made for its outputs go with it.
  const auto clash =
      RunEocal(inputs + " --output_dir=" + dir + "/new/out --report=" + dir + "/site/targets.csv");
  EXPECT_EQ(clash.exit_code, 1) << clash.output;
  EXPECT_FALSE(eocal_test::FileExists(dir + "/new")) << clash.output;
  const auto r = RunEocal(inputs + " --loss=none --output_dir=" + dir + "/out --report=" + dir +
                          "/out/site.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"T1.json", "T2.json", "T3.json", "targets.csv", "readings.csv",
                           "network.json", "site.html"})
    EXPECT_TRUE(eocal_test::FileExists(dir + "/out/" + name)) << name;
  const nlohmann::json network = ReadJson(dir + "/out/network.json");
  EXPECT_EQ(network["format"], "eocal-network-1");
  EXPECT_EQ(network["tracker_covariance"].size(), 21u);
  const nlohmann::json truth = ReadJson(dir + "/site/truth.json");
  // Each tracker's yaw within 4 sigma of its truth.
  for (int k = 0; k < 3; ++k) {
    const nlohmann::json cal = ReadJson(dir + "/out/T" + std::to_string(k + 1) + ".json");
    const double yaw = cal["euler_xyz_deg"]["yaw"];
    const double sigma = cal["sigma"]["yaw_deg"];
    const double true_yaw = truth["trackers"][k]["calibration"]["euler_xyz_deg"]["yaw"];
    EXPECT_LT(std::abs(std::remainder(yaw - true_yaw, 360.0)), 4 * sigma) << k;
  }
  eocal_test::WriteText(dir + "/r.csv",
                        "id,gimbal_az_deg,gimbal_el_deg,gimbal_range_m\nR,10,5,800\n");
  EXPECT_EQ(
      RunEocal("apply --calibration=" + dir + "/out/T2.json --input=" + dir + "/r.csv").exit_code,
      0);
  // apply --network: the unknown targets' readings by T1 and T2, angles only (the simulated
  // site's), intersected; each within 4.5 sigma of its truth on every axis.
  {
    const std::string obs = eocal_test::ReadText(dir + "/site/observations.csv");
    std::string readings = "tracker,id,gimbal_az_deg,gimbal_el_deg\n";
    for (size_t pos = obs.find('\n') + 1; pos < obs.size();) {
      const size_t nl = obs.find('\n', pos);
      const std::string line = obs.substr(pos, nl - pos);
      pos = nl + 1;
      if (line.rfind("T3,", 0) == 0 || line.find(",U") == std::string::npos) continue;
      size_t cut = line.find(',');
      for (int k = 0; k < 3; ++k) cut = line.find(',', cut + 1);
      readings += line.substr(0, cut) + "\n";
    }
    eocal_test::WriteText(dir + "/readings.csv", readings);
    const auto located = RunEocal("apply --network=" + dir + "/out/network.json --input=" + dir +
                                  "/readings.csv --output=" + dir + "/located.csv");
    ASSERT_EQ(located.exit_code, 0) << located.output;
    const std::string text = eocal_test::ReadText(dir + "/located.csv");
    int rows = 0;
    for (const auto& t : truth["targets"]) {
      const std::string id = t["id"];
      const size_t at = text.find("\n" + id + ",");
      if (id[0] != 'U') continue;
      ASSERT_NE(at, std::string::npos) << id;
      double v[10];
      ASSERT_EQ(std::sscanf(text.c_str() + at + id.size() + 2, "%lf,%lf,%lf,%lf,%lf,%lf", &v[0],
                            &v[1], &v[2], &v[3], &v[4], &v[5]),
                6);
      const double truth_xyz[3] = {t["e_m"], t["n_m"], t["u_m"]};
      for (int a = 0; a < 3; ++a) EXPECT_LT(std::abs(v[a] - truth_xyz[a]), 4.5 * v[3 + a]) << id;
      ++rows;
    }
    EXPECT_EQ(rows, 30);
  }
  // An observation of a tracker the trackers file does not have: an error, nothing written.
  const std::string before = eocal_test::ReadText(dir + "/out/targets.csv");
  eocal_test::WriteText(dir + "/bad.csv", "tracker,id,gimbal_az_deg,gimbal_el_deg\nT9,K1,10,5\n");
  const auto bad = RunEocal("adjust --observations=" + dir + "/bad.csv --targets=" + dir +
                            "/site/targets.csv --trackers=" + dir +
                            "/site/trackers.csv --output_dir=" + dir + "/out");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.output, HasSubstr("bad.csv:2:1: tracker 'T9' is not in the trackers file"));
  EXPECT_EQ(eocal_test::ReadText(dir + "/out/targets.csv"), before);
}

}  // namespace
