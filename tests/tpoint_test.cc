// Real pointing runs against TPOINT's published fits.
#include "eocal/tpoint.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <map>
#include <sstream>

#include "eocal/calibration_json.h"
#include "eocal/csv_reader.h"
#include "eocal/refine.h"
#include "eocal/simulate.h"
#include "io/file_text.h"
#include "test_support.h"

namespace eocal {
namespace {

// The one-sigma of a fitted term (in its unit), or empty.
std::optional<double> TermSigma(const RefineResult& result, int term) {
  const TermEstimate* t = FindTermEstimate(result.terms, term);
  return t ? t->sigma.value : std::nullopt;
}

using ::testing::HasSubstr;

// TPOINT's fits are plain least squares: no robust loss.
RefineOptions TermsOptions(std::initializer_list<AxisTerm> terms) {
  RefineOptions options;
  options.loss = LossType::kNone;
  options.sigma_arcsec = 1.0;
  for (AxisTerm t : terms) options.terms[t] = true;
  return options;
}

TEST(Tpoint, ReadsTheMmtRunWithSouthZeroAzimuth) {
  TpointReadOptions read;
  read.south_zero_azimuth = true;
  const TpointData data = ReadTpointIndat(eocal_test::DataPath("mmt/k_and_e.dat"), read);
  EXPECT_EQ(data.observations.size(), 80);
  EXPECT_NEAR(data.latitude_deg, 31 + 41 / 60.0 + 19.6 / 3600.0, 1e-9);
  EXPECT_TRUE(data.observations.AllReferencesAreDirections());
  // The last star: obs 231.97 (S=0) is 308.03 north_cw; raw -127.70 is 307.70.
  EXPECT_NEAR(data.observations.observations.back().gimbal_az_deg, 180.0 + 127.6968663, 1e-9);
  // Format detection on the real files: the INDAT file is TPOINT, the observations CSV is not.
  EXPECT_TRUE(LooksLikeTpoint(ReadFileToString(eocal_test::DataPath("mmt/k_and_e.dat"))));
  EXPECT_FALSE(LooksLikeTpoint(ReadFileToString(eocal_test::DataPath("paper_example.csv"))));
}

// The MMT run fitted with IA IE NPAE CA AN AW TF TX reproduces the reference values to 0.05 arcsec
// (../shared/realdata/README.md; converted from S=0 to north_cw: IA, CA, NPAE, AN change sign).
TEST(Tpoint, MmtFitMatchesTheReferenceTerms) {
  TpointReadOptions read;
  read.south_zero_azimuth = true;
  const TpointData data = ReadTpointIndat(eocal_test::DataPath("mmt/k_and_e.dat"), read);
  RefineOptions options = TermsOptions({kCA, kNPAE, kTF, kTX});
  RefineResult result;
  RefineSummary summary;
  Refine(options, data.observations, &result, &summary);
  ASSERT_TRUE(summary.converged) << summary.FullReport();
  const TpointIndexAndTilt t = TpointIndexAndTiltOf(result.calibration);
  constexpr double kTol = 0.05;
  EXPECT_NEAR(t.ia_arcsec, -1209.2612, kTol);
  EXPECT_NEAR(t.ie_arcsec, -2.9933, kTol);
  EXPECT_NEAR(t.an_arcsec, -2.4950, kTol);
  EXPECT_NEAR(t.aw_arcsec, -10.3347, kTol);
  const auto& terms = result.calibration.terms.arcsec;
  EXPECT_NEAR(terms[kNPAE], 3.4724, kTol);
  EXPECT_NEAR(terms[kCA], 5.9455, kTol);
  EXPECT_NEAR(terms[kTF], 21.4118, kTol);
  EXPECT_NEAR(terms[kTX], -2.7165, kTol);
  for (int k = 0; k < kNumAxisTerms; ++k)
    EXPECT_TRUE(TermSigma(result, k).has_value()) << AxisTermName(k);
  // The rigid 7-parameter model alone leaves several arcsec (sky RMS 5.7" per the issue).
  RefineResult rigid;
  RefineSummary rigid_summary;
  Refine(TermsOptions({}), data.observations, &rigid, &rigid_summary);
  EXPECT_GT(rigid.statistics.sky_rms_arcsec, 4.0);
  EXPECT_LT(result.statistics.sky_rms_arcsec, 1.2);
}

TEST(Tpoint, AllTermsZeroGiveExactlyTheSevenParameterResult) {
  TpointReadOptions read;
  read.south_zero_azimuth = true;
  const TpointData data = ReadTpointIndat(eocal_test::DataPath("mmt/k_and_e.dat"), read);
  RefineOptions with_terms = TermsOptions({kCA, kNPAE, kTF, kTX});
  for (int k = 0; k < kNumAxisTerms; ++k) with_terms.fixed.terms[k] = true;  // held at zero
  RefineResult a, b;
  RefineSummary sa, sb;
  Refine(with_terms, data.observations, &a, &sa);
  Refine(TermsOptions({}), data.observations, &b, &sb);
  const auto va = a.calibration.ParameterVector(), vb = b.calibration.ParameterVector();
  for (int k = 0; k < kNumParameters; ++k) EXPECT_NEAR(va[k], vb[k], 1e-9) << ParameterName(k);
  EXPECT_NEAR(a.statistics.sky_rms_arcsec, b.statistics.sky_rms_arcsec, 1e-6);
}

// Parses a TPOINT .mod file: term name -> (value, sigma) and the sky RMS.
std::map<std::string, std::pair<double, double>> ReadMod(const std::string& path, double* sky_rms) {
  std::ifstream in(path);
  std::map<std::string, std::pair<double, double>> out;
  std::string line;
  std::getline(in, line);  // caption
  std::getline(in, line);  // "T  54   3.1416 ..."
  std::istringstream head(line);
  std::string tag;
  int n = 0;
  head >> tag >> n >> *sky_rms;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string name;
    double value = 0, sigma = 0;
    if (!(ss >> name) || name == "END") break;
    ss >> value >> sigma;
    out[name] = {value, sigma};
  }
  return out;
}

TEST(Tpoint, AuxTelFitMatchesTpointWithinOnePublishedSigma) {
  const std::string dir = std::string(EOCAL_SHARED_DIR) + "/realdata/lsst_auxtel_20220406";
  if (!eocal_test::FileExists(dir + "/AT_point_data_20220406_tw004_corr.dat"))
    GTEST_SKIP() << "../shared/realdata is not present";
  const TpointData data =
      ReadTpointIndat(dir + "/AT_point_data_20220406_tw004_corr.dat", TpointReadOptions());
  ASSERT_EQ(data.observations.size(), 54);
  double sky_rms = 0;
  const auto mod = ReadMod(dir + "/at_20220406_ia_ie_an_aw_tx10_ca.mod", &sky_rms);
  ASSERT_EQ(mod.size(), 6u);
  // TPOINT's TX10 acts as TX on this run.
  RefineResult result;
  RefineSummary summary;
  Refine(TermsOptions({kCA, kTX}), data.observations, &result, &summary);
  ASSERT_TRUE(summary.converged) << summary.FullReport();
  const TpointIndexAndTilt t = TpointIndexAndTiltOf(result.calibration);
  auto within = [&](const char* name, double value) {
    const auto& [ref, sigma] = mod.at(name);
    EXPECT_NEAR(value, ref, sigma) << name << " (TPOINT " << ref << " +- " << sigma << ")";
  };
  within("IA", t.ia_arcsec);
  within("IE", t.ie_arcsec);
  within("AN", t.an_arcsec);
  within("AW", t.aw_arcsec);
  within("CA", result.calibration.terms.arcsec[kCA]);
  within("TX10", result.calibration.terms.arcsec[kTX]);
  EXPECT_NEAR(result.statistics.sky_rms_arcsec, sky_rms, 0.01 * sky_rms);
}

TEST(Tpoint, MalformedFilesGiveLocations) {
  try {
    ParseTpointIndat("caption\n-30 14 40\n10 20 10 x\n", "bad.dat", TpointReadOptions());
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("bad.dat:3:10"));
  }
  EXPECT_THROW(ParseTpointIndat("caption\n-30 14 40\nEND\n", "empty.dat", TpointReadOptions()),
               Error);
  EXPECT_THROW(ParseTpointIndat("caption\n1 2 3\n10 95 10 20\n", "el.dat", TpointReadOptions()),
               Error);
  std::string error;
  TermSet enabled;
  EXPECT_FALSE(ParseTermList("CA,IA", &enabled, &error));
  EXPECT_THAT(error, HasSubstr("already one of the 7 parameters"));
  EXPECT_TRUE(ParseTermList("ca, npae,TF", &enabled, &error));
  EXPECT_TRUE(enabled[kCA] && enabled[kNPAE] && enabled[kTF] && !enabled[kTX]);
  // A file that is neither a calibration JSON nor a term list (an observations CSV given as
  // --calibration) says what a calibration is.
  try {
    ParseTpointTermList("id,gimbal_az_deg\nS1,10\n", "obs.csv");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("obs.csv:2:1"));
    EXPECT_THAT(e.hint(), HasSubstr("eocal calibrate --output"));
  }
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

TEST(Tpoint, TermListRoundTripsAndRebuildsTheCalibration) {
  TpointReadOptions read;
  read.south_zero_azimuth = true;
  const TpointData data = ReadTpointIndat(eocal_test::DataPath("mmt/k_and_e.dat"), read);
  RefineOptions options;
  for (int k : {kTermCA, kTermNPAE, kTermTF, kTermTX}) options.terms[k] = true;
  RefineResult result;
  RefineSummary summary;
  Refine(options, data.observations, &result, &summary);
  const TpointIndexAndTilt t = TpointIndexAndTiltOf(result.calibration);
  // IA, IE, AN, AW and the terms back to the same calibration.
  const Calibration rebuilt = CalibrationFromTpoint(t, result.calibration.terms);
  EXPECT_LT((rebuilt.local_from_gimbal - result.calibration.local_from_gimbal).norm(), 1e-12);
  EXPECT_NEAR(rebuilt.pitch_offset_deg, result.calibration.pitch_offset_deg, 1e-15);
  TpointTermList list;
  list.caption = "test";
  list.num_observations = 80;
  list.sky_rms_arcsec = result.statistics.sky_rms_arcsec;
  list.terms = {{"IA", {t.ia_arcsec, 0.1}},
                {"IE", {t.ie_arcsec, 0.1}},
                {"AN", {t.an_arcsec, 0.1}},
                {"AW", {t.aw_arcsec, 0.1}}};
  for (int k = 0; k < kNumAxisTerms; ++k)
    list.terms.push_back(
        {AxisTermName(k), {result.calibration.terms.arcsec[k], *TermSigma(result, k)}});
  const std::string text = FormatTpointTermList(list);
  EXPECT_THAT(text, HasSubstr("  TF "));
  const TpointTermList back = ParseTpointTermList(text, "model.txt");
  ASSERT_EQ(back.terms.size(), 8u);
  EXPECT_NEAR(back.sky_rms_arcsec, list.sky_rms_arcsec, 1e-4);
  const Calibration from_list = CalibrationFromTermList(back, "model.txt");
  // Written to 1e-4 arcsec: the pointing agrees to that.
  const GimbalReading reading{200.0, 45.0, 1.0};
  const Eigen::Vector3d a = DirectionInLocal(result.calibration, reading.az_deg, reading.el_deg);
  const Eigen::Vector3d b = DirectionInLocal(from_list, reading.az_deg, reading.el_deg);
  // The angle by atan2(|a x b|, a.b): acos of the dot product cannot resolve 1e-3 arcsec (one
  // ulp below 1 is already 0.003 arcsec).
  EXPECT_LT(std::atan2(a.cross(b).norm(), a.dot(b)) * kArcsecPerRad, 1e-3);
  EXPECT_THROW(ParseTpointTermList("cap\nT 1 2\n  IA 1 0\n", "x"), Error);  // no END
  TpointTermList bogus = back;
  bogus.terms.push_back({"HVD", {1.0, 0.0}});
  EXPECT_THROW(CalibrationFromTermList(bogus, "x"), Error);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// With one face CA and NPAE are nearly indistinguishable (with the azimuth index); with both faces
// CA changes sign on the sky and they separate.
TEST(Tpoint, BothFacesSeparateCollimationFromNpae) {
  Calibration truth = Calibration::FromParameters({0.001, -0.002, 0.05}, Eigen::Vector3d::Zero(),
                                                  0.003, AzimuthConvention::kNorthClockwise);
  truth.terms.arcsec = {30.0, -20.0, 0.0, 0.0};
  auto fit = [&](bool both, RefineResult* result, RefineSummary* summary) {
    SimulationOptions sim;
    sim.num_targets = 120;
    sim.reference_ranges = false;
    sim.gimbal_ranges = false;
    sim.min_el_deg = 15.0;
    sim.max_el_deg = 80.0;
    sim.angle_noise_arcsec = 1.0;
    sim.both_faces = both;
    sim.seed = 4;
    const SimulatedSurvey survey = Simulate(sim, truth);
    RefineOptions options;
    options.sigma_arcsec = 1.0;
    for (int k : {kTermCA, kTermNPAE}) options.terms[k] = true;
    Refine(options, survey.observations, result, summary);
    return survey;
  };
  RefineResult one, two;
  RefineSummary s1, s2;
  fit(false, &one, &s1);
  const SimulatedSurvey survey = fit(true, &two, &s2);
  int face2 = 0;
  for (const Observation& o : survey.observations.observations) face2 += o.face == 2;
  EXPECT_EQ(face2, 60);
  ASSERT_TRUE(TermSigma(one, kCA) && TermSigma(two, kCA));
  // Both faces determine CA and NPAE several times better.
  EXPECT_LT(*TermSigma(two, kCA) * 3, *TermSigma(one, kCA));
  EXPECT_LT(*TermSigma(two, kNPAE) * 3, *TermSigma(one, kNPAE));
  for (int k : {kCA, kNPAE}) {
    EXPECT_NEAR(two.calibration.terms.arcsec[k], truth.terms.arcsec[k], 4 * *TermSigma(two, k))
        << AxisTermName(k);
    EXPECT_LT(*TermSigma(two, k), 1.0) << AxisTermName(k);
  }
  bool warned = false;
  for (const std::string& w : s1.warnings)
    warned = warned || w.find("CA and NPAE are strongly correlated") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Tpoint, FaceColumnInTheCsv) {
  const ObservationSet set = ParseObservationsCsv(
      "gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,face\n10,20,10,20,1\n190,160,10,20,2\n",
      "faces.csv", CsvReadOptions());
  EXPECT_EQ(set.observations[1].face, 2);
  EXPECT_THROW(ParseObservationsCsv(
                   "gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,face\n10,120,10,20,1\n",
                   "f.csv", CsvReadOptions()),
               Error);
  EXPECT_THROW(ParseObservationsCsv(
                   "gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,face\n10,20,10,20,3\n",
                   "f.csv", CsvReadOptions()),
               Error);
  // Face 2 guidance points the same way as face 1.
  Calibration c = Calibration::FromParameters({0.01, 0.02, 3.0}, Eigen::Vector3d::Zero(), 0.01,
                                              AzimuthConvention::kNorthClockwise);
  c.terms.arcsec = {40.0, -25.0, 10.0, 3.0};
  const Eigen::Vector3d dir = UnitVectorFromAzEl(123.0, 40.0, AzimuthConvention::kNorthClockwise);
  const GimbalReading f1 = GimbalCommandForDirection(c, dir, 1),
                      f2 = GimbalCommandForDirection(c, dir, 2);
  EXPECT_GT(f2.el_deg, 90.0);
  EXPECT_LT((DirectionInLocal(c, f1.az_deg, f1.el_deg) - dir).norm(), 1e-12);
  EXPECT_LT((DirectionInLocal(c, f2.az_deg, f2.el_deg) - dir).norm(), 1e-12);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

std::map<std::string, std::pair<double, double>> TermsOf(const TpointTermList& list) {
  std::map<std::string, std::pair<double, double>> m;
  for (const auto& [name, vs] : list.terms) m[name == "TX10" ? "TX" : name] = vs;
  return m;
}

// Every TPOINT .mod in ../shared/realdata whose terms eocal fits (and whose star count is the
// file's), refitted through `eocal calibrate --tpoint_output`: the same terms, TPOINT's sigmas
// within 1%, the sky RMS within 0.1%, values within 0.1 arcsec or 5% of a sigma (rigorous axis
// terms against TPOINT's first-order forms differ in the second order on the poorly conditioned
// 2020 runs; docs/terms.md).
TEST(TpointInterop, TermListsMatchEveryFittablePublishedFit) {
  const std::string root = std::string(EOCAL_SHARED_DIR) + "/realdata/";
  struct Spec {
    const char *data, *mod, *terms;
  };
  const Spec specs[] = {
      {"lsst_auxtel_20220406/AT_point_data_20220406_tw004_corr.dat",
       "lsst_auxtel_20220406/at_20220406_ia_ie_an_aw_tx10_ca.mod", "CA,TX"},
      {"lsst_auxtel_20200125/AT_point_file_20200125.dat",
       "lsst_auxtel_20200125/at_20200125_manual_same_coeff_as_before.mod", "NPAE,TX"},
      {"lsst_auxtel_20200125/AT_point_file_20200125.dat",
       "lsst_auxtel_20200125/at_20200125_manual_try1.mod", "NPAE,TF,TX"},
      {"lsst_auxtel_20200219/AT_point_file_20200219T031756.dat",
       "lsst_auxtel_20200219/at_20200219_fauto.mod", "NPAE"}};
  if (!eocal_test::FileExists(root + specs[0].data))
    GTEST_SKIP() << "../shared/realdata is not present";
  for (const Spec& s : specs) {
    SCOPED_TRACE(s.mod);
    const std::string out = eocal_test::TempDir() + "/o.mod";
    const auto r = eocal_test::RunEocal("calibrate --observations=" + root + s.data +
                                        " --loss=none --terms=" + s.terms +
                                        " --allow_unusable --tpoint_output=" + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const TpointTermList ours = ParseTpointTermList(ReadFileToString(out), out);
    const TpointTermList ref = ParseTpointTermList(ReadFileToString(root + s.mod), s.mod);
    EXPECT_EQ(ours.num_observations, ref.num_observations);
    EXPECT_NEAR(ours.sky_rms_arcsec, ref.sky_rms_arcsec, 1e-3 * ref.sky_rms_arcsec);
    const auto a = TermsOf(ours);
    auto b = TermsOf(ref);
    for (auto it = b.begin(); it != b.end();)  // terms TPOINT held at 0 ("=CA +0.0000")
      it = it->second.first == 0.0 && it->second.second == 0.0 ? b.erase(it) : std::next(it);
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [name, vs] : b) {
      ASSERT_TRUE(a.count(name)) << name;
      EXPECT_NEAR(a.at(name).first, vs.first, std::max(0.1, 0.05 * vs.second)) << name;
      EXPECT_NEAR(a.at(name).second, vs.second, 0.01 * vs.second) << name;
    }
  }
}

// The MMT run read with azimuths from South: the term list is in the file's S=0 convention (IA,
// CA, NPAE and AN keep the reference's signs), says so, and `eocal apply` with it reproduces the
// fit's corrected directions of the stars, read in S=0 too.
TEST(TpointInterop, SouthZeroTermListKeepsTheFilesSignsAndAppliesBack) {
  const std::string dir = eocal_test::TempDir();
  const auto r = eocal_test::RunEocal(
      "calibrate --observations=" + eocal_test::DataPath("mmt/k_and_e.dat") +
      " --tpoint_south_zero --terms=CA,NPAE,TF,TX --loss=none --tpoint_output=" + dir +
      "/mmt.mod --output=" + dir + "/mmt.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TpointTermList list = ParseTpointTermList(ReadFileToString(dir + "/mmt.mod"), "mmt.mod");
  EXPECT_TRUE(list.south_zero);
  const auto t = TermsOf(list);
  // tests/data/mmt/README.md: the reference fit in the file's S=0 azimuth.
  const std::pair<const char*, double> reference[] = {
      {"IA", 1209.2612}, {"IE", -2.9933},  {"NPAE", -3.4724}, {"CA", -5.9455},
      {"AN", 2.4950},    {"AW", -10.3347}, {"TF", 21.4118},   {"TX", -2.7165}};
  for (const auto& [name, value] : reference) EXPECT_NEAR(t.at(name).first, value, 0.05) << name;
  for (const auto& [name, value] : reference) EXPECT_GT(t.at(name).second, 0.0) << name;
  // Stars read in S=0 through apply equal the fit's model directions (the JSON, north_cw).
  TpointReadOptions read;
  read.south_zero_azimuth = true;
  const TpointData data = ReadTpointIndat(eocal_test::DataPath("mmt/k_and_e.dat"), read);
  std::string csv = "id,gimbal_az_deg,gimbal_el_deg\n";
  char line[128];
  for (int i = 0; i < 5; ++i) {
    const Observation& o = data.observations.observations[i];
    std::snprintf(line, sizeof(line), "s%d,%.10f,%.10f\n", i, 180.0 - o.gimbal_az_deg,
                  o.gimbal_el_deg);
    csv += line;
  }
  eocal_test::WriteText(dir + "/stars.csv", csv);
  const auto a = eocal_test::RunEocal("apply --calibration=" + dir + "/mmt.mod --input=" + dir +
                                      "/stars.csv --output=" + dir + "/dirs.csv");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const Calibration fit = ReadCalibrationJson(dir + "/mmt.json").calibration;
  std::istringstream in(ReadFileToString(dir + "/dirs.csv"));
  std::string row;
  std::getline(in, row);
  EXPECT_EQ(row, "id,az_deg,el_deg,sigma_az_arcsec,sigma_el_arcsec");
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(std::getline(in, row));
    double az, el, saz, sel;
    ASSERT_EQ(std::sscanf(row.c_str(), "s%*d,%lf,%lf,%lf,%lf", &az, &el, &saz, &sel), 4) << row;
    const Observation& o = data.observations.observations[i];
    const AzEl model = AzElFromVector(DirectionInLocal(fit, o.gimbal_az_deg, o.gimbal_el_deg),
                                      AzimuthConvention::kNorthClockwise);
    EXPECT_NEAR(WrapDeg180(180.0 - az - model.az_deg) * 3600 * std::cos(DegToRad(el)), 0.0, 0.01);
    EXPECT_NEAR((el - model.el_deg) * 3600, 0.0, 0.01);
    EXPECT_GT(saz, 0.0);  // sigmas from the term list's
    EXPECT_GT(sel, 0.0);
  }
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// A run read in S=0 shows its model as TPOINT does, in the terminal and the report: the same
// names, signs and sigmas as the term list it writes (one truth across the views).
TEST(TpointInterop, SouthZeroRunShowsTheTermListsValuesEverywhere) {
  const std::string dir = eocal_test::TempDir();
  const auto r = eocal_test::RunEocal(
      "calibrate --observations=" + eocal_test::DataPath("mmt/k_and_e.dat") +
      " --tpoint_south_zero --terms=CA,NPAE,TF,TX --loss=none --tpoint_output=" + dir +
      "/m.mod --report=" + dir + "/r.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TpointTermList list = ParseTpointTermList(ReadFileToString(dir + "/m.mod"), dir + "/m.mod");
  const std::string report = ReadFileToString(dir + "/r.html");
  EXPECT_NE(r.output.find("sigma: TPOINT's"), std::string::npos);
  for (const auto& [name, vs] : list.terms) {
    char line[128], cell[128];
    std::snprintf(line, sizeof(line), "  %-6s %+12.4f arcsec  +- %.4f", name.c_str(), vs.first,
                  vs.second);
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
    std::snprintf(cell, sizeof(cell), "<td class=\"l\">%s</td><td>%+.4f</td><td>%.4f</td>",
                  name.c_str(), vs.first, vs.second);
    EXPECT_NE(report.find(cell), std::string::npos) << cell;
  }
  // The north_cw value of CA (the opposite sign) is shown nowhere.
  EXPECT_EQ(r.output.find("CA                 "), std::string::npos);
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// --exclude takes TPOINT's star numbers ("[0044]" or "44") as well as ids; the summary counts
// the masked stars; an unknown one is a usage error whose hint shows a valid id.
TEST(TpointInterop, ExcludeTakesStarNumbers) {
  const std::string dir = eocal_test::TempDir();
  std::string text = "test run\n: ALTAZ\n+32 00 00 2026 12 22 20 0 0 0\n";
  for (int k = 0; k < 30; ++k) {
    char line[160];
    const double az = 12.0 * k, el = 20.0 + 2.0 * (k % 20);
    std::snprintf(line, sizeof(line), "%.6f %.6f %.6f %.6f ; [%04d] star%02d\n", az, el, az + 0.01,
                  el + 0.005, 40 + k, k);
    text += line;
  }
  eocal_test::WriteText(dir + "/run.dat", text + "END\n");
  const auto r =
      eocal_test::RunEocal("calibrate --observations=" + dir +
                           "/run.dat --loss=none --exclude=[0044],45 --output=" + dir + "/c.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("30 observations (2 masked, "), std::string::npos) << r.output;
  const auto bad =
      eocal_test::RunEocal("calibrate --observations=" + dir + "/run.dat --exclude=99");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("e.g. 'star00'"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// Every TPOINT term list in ../shared/realdata reads, and is written back byte for byte (its
// layout, order, spelling and '&'/'=' marks).
TEST(TpointInterop, EveryPublishedTermListReadsAndWritesBackByteForByte) {
  const std::string root = std::string(EOCAL_SHARED_DIR) + "/realdata/";
  const char* mods[] = {"lsst_auxtel_20220406/at_20220406_fauto.mod",
                        "lsst_auxtel_20220406/at_20220406_ia_ie_an_aw_tx10_ca.mod",
                        "lsst_auxtel_20200219/at_20200219_fauto.mod",
                        "lsst_auxtel_20200219/at_20200219_manual.mod",
                        "lsst_auxtel_20200125/at_20200125_fauto.mod",
                        "lsst_auxtel_20200125/at_20200125_manual_try1.mod",
                        "lsst_auxtel_20200125/at_20200125_manual_same_coeff_as_before.mod"};
  if (!eocal_test::FileExists(root + mods[0])) GTEST_SKIP() << "../shared/realdata is not present";
  for (const char* mod : mods) {
    SCOPED_TRACE(mod);
    const std::string text = ReadFileToString(root + mod);
    const TpointTermList list = ParseTpointTermList(text, mod);
    EXPECT_EQ(FormatTpointTermList(list), text);
    // Through a record (what `eocal apply` and Python read) and back.
    const CalibrationRecord record = RecordFromTermList(list, mod);
    TpointTermList again = TermListOfRecord(record, list.caption, false);
    for (size_t k = 0; k < list.terms.size(); ++k) {
      ASSERT_LT(k, again.terms.size());
      EXPECT_EQ(again.terms[k].first, list.terms[k].first);
      EXPECT_NEAR(again.terms[k].second.first, list.terms[k].second.first, 5e-5);
      EXPECT_EQ(again.MarkOf(k), list.MarkOf(k));
    }
  }
}

struct PublishedFit {
  const char *data, *mod, *terms, *fix, *exclude;
};

// Fits a run with exactly a published model's terms and fixes (`eocal calibrate --loss=none
// --tpoint_output`): every value within 0.3 of its published sigma, the sigmas within 2%, the
// sky RMS within 1% and the star count equal.
void ExpectReproduces(const PublishedFit& f) {
  const std::string root = std::string(EOCAL_SHARED_DIR) + "/realdata/";
  const std::string out = eocal_test::TempDir() + "/fit.mod";
  const auto r =
      eocal_test::RunEocal("calibrate --observations=" + root + f.data + " --terms=" + f.terms +
                           (*f.fix ? std::string(" --fix=") + f.fix : "") +
                           (*f.exclude ? std::string(" --exclude=") + f.exclude : "") +
                           " --loss=none --allow_unusable --tpoint_output=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TpointTermList ours = ParseTpointTermList(ReadFileToString(out), out);
  const TpointTermList ref = ParseTpointTermList(ReadFileToString(root + f.mod), f.mod);
  EXPECT_EQ(ours.num_observations, ref.num_observations);
  EXPECT_EQ(ours.caption, ref.caption);
  EXPECT_NEAR(ours.sky_rms_arcsec, ref.sky_rms_arcsec, 0.01 * ref.sky_rms_arcsec);
  std::map<std::string, std::pair<double, double>> a;
  for (const auto& [name, vs] : ours.terms) a[name] = vs;
  for (size_t k = 0; k < ref.terms.size(); ++k) {
    const auto& [name, vs] = ref.terms[k];
    ASSERT_TRUE(a.count(name)) << name;
    if (ref.MarkOf(k) == '=') {
      EXPECT_EQ(a.at(name).first, vs.first) << name;
      continue;
    }
    EXPECT_NEAR(a.at(name).first, vs.first, 0.3 * vs.second) << name;
    EXPECT_NEAR(a.at(name).second, vs.second, 0.02 * vs.second) << name;
  }
}

// TPOINT's automatic (fauto) 17-term model of AuxTel 2022: IE and NPAE held at 0, star [0039]
// left out (its T line counts 53 of the 54).
TEST(TpointInterop, ReproducesTheAuxTel2022HarmonicModel) {
  if (!eocal_test::FileExists(std::string(EOCAL_SHARED_DIR) + "/realdata/lsst_auxtel_20220406"))
    GTEST_SKIP() << "../shared/realdata is not present";
  ExpectReproduces({"lsst_auxtel_20220406/AT_point_data_20220406_tw004_corr.dat",
                    "lsst_auxtel_20220406/at_20220406_fauto.mod",
                    "HASA2,HACA3,HESA2,HECA2,HESA3,HECA4,HESE,HECE3,NPAE,CA,HSSE5,TF,TX10",
                    "IE,NPAE", "39"});
}

// The 2020-02-19 manual model with the Nasmyth rotator terms NRX and NRY.
TEST(TpointInterop, ReproducesTheAuxTel2020NasmythModel) {
  if (!eocal_test::FileExists(std::string(EOCAL_SHARED_DIR) + "/realdata/lsst_auxtel_20200219"))
    GTEST_SKIP() << "../shared/realdata is not present";
  ExpectReproduces({"lsst_auxtel_20200219/AT_point_file_20200219T031756.dat",
                    "lsst_auxtel_20200219/at_20200219_manual.mod", "CA,NRX,NRY", "", ""});
}

// A list written from a harmonic fit reads back (apply's and Python's reader) to the same numbers,
// and applying it gives the fit's directions.
TEST(TpointInterop, HarmonicTermListReadsBackToTheFit) {
  const std::string dir = eocal_test::TempDir();
  const auto sim = eocal_test::RunEocal(
      "simulate --directions --num_targets=120 --min_el_deg=15 --max_el_deg=85 "
      "--angle_noise_arcsec=1 --tx=0 --ty=0 --tz=0 --term_truth=HASA2:2,HECE3:-15,NRX:4 "
      "--output=" +
      dir + "/stars.csv");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const auto fit = eocal_test::RunEocal("calibrate --observations=" + dir +
                                        "/stars.csv --terms=HASA2,HECE3,NRX --loss=none "
                                        "--output=" +
                                        dir + "/fit.json --tpoint_output=" + dir + "/fit.mod");
  ASSERT_EQ(fit.exit_code, 0) << fit.output;
  const CalibrationRecord json = ReadCalibrationJson(dir + "/fit.json");
  const CalibrationRecord mod = RecordFromTermList(
      ParseTpointTermList(ReadFileToString(dir + "/fit.mod"), "fit.mod"), "fit.mod");
  for (const char* name : {"HASA2", "HECE3", "NRX"})
    EXPECT_NEAR(mod.calibration.TermValue(FindTerm(name)),
                json.calibration.TermValue(FindTerm(name)), 5e-5)
        << name;
  for (const Eigen::Vector2d& ae : {Eigen::Vector2d(10, 20), Eigen::Vector2d(200, 70)})
    EXPECT_LT((DirectionInLocal(mod.calibration, ae[0], ae[1]) -
               DirectionInLocal(json.calibration, ae[0], ae[1]))
                  .norm(),
              1e-9);
}

// A term list in TPOINT's S=0 convention with harmonics and encoder-centring terms reads back to
// the fit's north_cw model (the directions agree), and NRX, NRY, which have no S=0 form, are
// refused.
TEST(TpointInterop, SouthZeroTermListWithHarmonicsAppliesBack) {
  const std::string dir = eocal_test::TempDir();
  const std::string run = "calibrate --observations=" + eocal_test::DataPath("mmt/k_and_e.dat") +
                          " --tpoint_south_zero --loss=none --allow_unusable";
  const auto r =
      eocal_test::RunEocal(run + " --terms=CA,TF,TX,HASA2,HACA3,HESA2,ACES,ACEC" +
                           " --tpoint_output=" + dir + "/sz.mod --output=" + dir + "/sz.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const CalibrationRecord json = ReadCalibrationJson(dir + "/sz.json");
  const TpointTermList list = ParseTpointTermList(ReadFileToString(dir + "/sz.mod"), "sz.mod");
  ASSERT_TRUE(list.south_zero);
  const Calibration back = CalibrationFromTermList(list, "sz.mod");
  for (const char* name : {"HASA2", "HACA3", "HESA2", "ACES", "ACEC"})
    EXPECT_NEAR(back.TermValue(FindTerm(name)), json.calibration.TermValue(FindTerm(name)), 5e-5)
        << name;
  // FirstOrderSouthZeroSign(): HESA2 (E result, sin 2A) and ACES change sign in S=0; HASA2 (A
  // result, sin 2A) and HACA3 (A result, cos 3A) keep it.
  for (const auto& [name, sign] : {std::pair<const char*, double>{"HESA2", -1.0},
                                   {"ACES", -1.0},
                                   {"HASA2", 1.0},
                                   {"HACA3", 1.0}})
    EXPECT_NEAR(TermsOf(list).at(name).first, sign * json.calibration.TermValue(FindTerm(name)),
                5e-5)
        << name;
  for (const Eigen::Vector2d& ae : {Eigen::Vector2d(10, 20), Eigen::Vector2d(250, 65)})
    EXPECT_LT(
        (DirectionInLocal(back, ae[0], ae[1]) - DirectionInLocal(json.calibration, ae[0], ae[1]))
            .norm(),
        1e-9);
  const auto nrx = eocal_test::RunEocal(run + " --terms=CA,NRX");
  EXPECT_EQ(nrx.exit_code, 2);
  EXPECT_THAT(nrx.output, HasSubstr("no form in TPOINT's S=0"));
}

}  // namespace
}  // namespace eocal
