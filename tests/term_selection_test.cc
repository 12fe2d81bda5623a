// Automatic term selection: on simulated surveys it finds the terms that are there and no other;
// on the MMT run it reaches the 8-term reference fit's sky RMS within 5%; on the AuxTel runs of
// ../shared/realdata (when present) it chooses no term TPOINT's published fits show to be
// insignificant.
#include "eocal/term_selection.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "eocal/csv_reader.h"
#include "eocal/simulate.h"
#include "eocal/tpoint.h"
#include "io/file_text.h"
#include "test_support.h"

namespace eocal {
namespace {

TEST(TermSelection, FindsThePlantedTermsAndNoOther) {
  Calibration truth = Calibration::FromParameters({0.1, -0.2, 12.0}, {0.15, -0.1, 0.25}, -0.05,
                                                  AzimuthConvention::kNorthClockwise);
  truth.SetTermValue(kTermCA, 30.0);  // arcsec
  truth.SetTermValue(kTermTF, 20.0);
  SimulationOptions sim;
  sim.num_targets = 200;
  sim.min_el_deg = 5.0;
  sim.max_el_deg = 80.0;
  sim.reference_ranges = false;
  sim.gimbal_ranges = false;
  sim.seed = 3;
  RefineOptions base;
  base.loss = LossType::kNone;
  // Among the classic terms (with the harmonics, cos 2E fits this noise as well as TF's cos E
  // with the pitch offset: the data cannot tell them apart).
  TermSelectionOptions classic;
  std::string error;
  ASSERT_TRUE(ParseTermList("CA,NPAE,TF,TX", &classic.candidates, &error)) << error;
  const TermSelection ts = SelectTerms(base, Simulate(sim, truth).observations, classic);
  EXPECT_EQ(SelectedTermsText(ts.selected), "CA TF");
  ASSERT_GE(ts.path.size(), 3u);
  EXPECT_EQ(ts.path.front().action, TermSelectionStep::Action::kStart);
  EXPECT_EQ(ts.path.back().action, TermSelectionStep::Action::kStop);
  for (size_t k = 1; k + 1 < ts.path.size(); ++k) {
    if (ts.path[k].action == TermSelectionStep::Action::kEnter) {
      EXPECT_LT(ts.path[k].bic, ts.path[k - 1].bic);
    }
  }
}

TEST(TermSelection, MmtRunReachesTheReferenceFit) {
  TpointReadOptions read;
  read.south_zero_azimuth = true;
  const ObservationSet set =
      ReadTpointIndat(eocal_test::DataPath("mmt/k_and_e.dat"), read).observations;
  RefineOptions o;
  o.loss = LossType::kNone;
  const TermSelection ts = SelectTerms(o, set, {});
  RefineOptions with = o;
  with.terms = ts.selected;
  RefineResult r_auto, r_all;
  RefineSummary s_auto, s_all;
  Refine(with, set, &r_auto, &s_auto);
  std::string error;
  ASSERT_TRUE(ParseTermList("CA,NPAE,TF,TX", &with.terms, &error));
  Refine(with, set, &r_all, &s_all);  // the 8-term reference fit (tests/data/mmt/README.md)
  EXPECT_LE(r_auto.statistics.sky_rms_arcsec, 1.05 * r_all.statistics.sky_rms_arcsec)
      << SelectedTermsText(ts.selected);
  for (const TermEstimate& e : r_auto.terms) EXPECT_GE(std::abs(*e.t_statistic()), 3.0) << e.name();
}

// name -> |value / sigma| of a published TPOINT fit.
std::map<std::string, double> Significance(const std::string& path) {
  const TpointTermList list = ParseTpointTermList(ReadFileToString(path), path);
  std::map<std::string, double> t;
  for (const auto& [name, vs] : list.terms)
    if (vs.second > 0) t[name == "TX10" ? "TX" : name] = std::abs(vs.first / vs.second);
  return t;
}

TEST(TermSelection, AuxTelRunsChooseNoTermTpointFoundInsignificant) {
  const std::string root = std::string(EOCAL_SHARED_DIR) + "/realdata/";
  struct Run {
    const char* data;
    std::vector<const char*> mods;
  };
  const Run runs[] = {{"lsst_auxtel_20220406/AT_point_data_20220406_tw004_corr.dat",
                       // (at_20220406_fauto.mod fits harmonics, which are not candidates.)
                       {"lsst_auxtel_20220406/at_20220406_ia_ie_an_aw_tx10_ca.mod"}},
                      {"lsst_auxtel_20200125/AT_point_file_20200125.dat",
                       {"lsst_auxtel_20200125/at_20200125_fauto.mod",
                        "lsst_auxtel_20200125/at_20200125_manual_same_coeff_as_before.mod",
                        "lsst_auxtel_20200125/at_20200125_manual_try1.mod"}},
                      {"lsst_auxtel_20200219/AT_point_file_20200219T031756.dat",
                       {"lsst_auxtel_20200219/at_20200219_fauto.mod",
                        "lsst_auxtel_20200219/at_20200219_manual.mod"}}};
  if (!eocal_test::FileExists(root + runs[0].data))
    GTEST_SKIP() << "../shared/realdata is not present";
  for (const Run& run : runs) {
    SCOPED_TRACE(run.data);
    const ObservationSet set = ReadTpointIndat(root + run.data, {}).observations;
    RefineOptions o;
    o.loss = LossType::kNone;
    const TermSelection ts = SelectTerms(o, set, {});
    for (int k = 0; k < kNumTerms; ++k) {
      if (!ts.selected[k]) continue;
      for (const char* mod : run.mods) {
        const auto t = Significance(root + mod);
        if (t.count(TermName(k))) {
          EXPECT_GE(t.at(TermName(k)), 2.0) << TermName(k) << " in " << mod;
        }
      }
    }
  }
  // Where a published fit used the same terms, the same sky RMS (the fit itself is checked
  // against TPOINT in tpoint_test.cc); the 2020-02-19 fauto chose NPAE as eocal does.
  const ObservationSet feb = ReadTpointIndat(root + runs[2].data, {}).observations;
  RefineOptions o;
  o.loss = LossType::kNone;
  TermSelectionOptions classic;
  std::string error;
  ASSERT_TRUE(ParseTermList("CA,NPAE,TF,TX", &classic.candidates, &error)) << error;
  EXPECT_EQ(SelectedTermsText(SelectTerms(o, feb, classic).selected), "NPAE");
}

// Over the whole vocabulary (the default candidates, harmonics to frequency 5), the AuxTel 2022
// run (star [0039] left out, as TPOINT did) reaches at most 1.45" with every chosen term at
// |t| >= 3, and its 10-fold cross-validated pointing error is no worse than that of TPOINT's
// 17-term fauto model fitted by eocal: the extra terms are real, not over-fitting.
TEST(TermSelection, AuxTel2022ReachesTpointsHarmonicFitWithoutOverfitting) {
  const std::string dir = std::string(EOCAL_SHARED_DIR) + "/realdata/lsst_auxtel_20220406";
  const std::string data = dir + "/AT_point_data_20220406_tw004_corr.dat";
  if (!eocal_test::FileExists(data)) GTEST_SKIP() << "../shared/realdata is not present";
  const std::string out = eocal_test::TempDir();
  auto run = [&](const std::string& terms, const std::string& json) {
    const auto r =
        eocal_test::RunEocal("calibrate --observations=" + data + " --exclude=39 " + terms +
                             " --loss=none --cross_validate=10 --output=" + out + "/" + json +
                             " --tpoint_output=" + out + "/" + json + ".mod");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return nlohmann::json::parse(ReadFileToString(out + "/" + json));
  };
  const auto autofit = run("--terms=auto", "auto.json");
  const auto fauto =
      run("--terms=HASA2,HACA3,HESA2,HECA2,HESA3,HECA4,HESE,HECE3,NPAE,CA,HSSE5,TF,TX10 "
          "--fix=IE,NPAE",
          "fauto.json");
  EXPECT_LE(autofit["sky_rms_arcsec"].get<double>(), 1.45);
  EXPECT_NEAR(fauto["sky_rms_arcsec"].get<double>(), 1.3005, 0.013);
  for (const auto& [name, term] : autofit["terms"].items())
    EXPECT_GE(std::abs(term["t_statistic"].get<double>()), 3.0) << name;
  EXPECT_GE(autofit["terms"].size(), 5u);
  EXPECT_EQ(autofit["predicted_pointing"]["source"], "cross-validation");
  EXPECT_LE(autofit["predicted_pointing"]["rms_arcsec"].get<double>(),
            fauto["predicted_pointing"]["rms_arcsec"].get<double>());
  // The term list marks the chosen terms with TPOINT's '&' (fauto's mark), and only those.
  const TpointTermList list =
      ParseTpointTermList(ReadFileToString(out + "/auto.json.mod"), "auto.json.mod");
  int marked = 0;
  for (size_t k = 0; k < list.terms.size(); ++k) {
    const bool chosen = autofit["terms"].contains(list.terms[k].first);
    EXPECT_EQ(list.MarkOf(k) == '&', chosen) << list.terms[k].first;
    marked += list.MarkOf(k) == '&';
  }
  EXPECT_EQ(marked, static_cast<int>(autofit["terms"].size()));
  EXPECT_EQ(list.num_observations, 53);
}

}  // namespace
}  // namespace eocal
