#include "eocal/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <vector>

#include "eocal/calibrate.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

std::string MakeReport(std::string* path_out) {
  SimulationOptions sim;
  sim.num_targets = 120;
  sim.outlier_fraction = 0.1;
  const SimulatedSurvey survey =
      Simulate(sim, Calibration::FromParameters({0.1, -0.2, 5}, Eigen::Vector3d(0.2, 0.1, -0.1),
                                                0.03, AzimuthConvention::kNorthClockwise));
  CalibrateOptions options;
  options.refine.loss = LossType::kCauchy;
  CalibrationRecord record;
  Calibrate(options, survey.observations, &record, nullptr);
  PaperFlowOptions po;
  po.max_iterations = 50;
  Calibration ignored;
  PaperFlowSummary ps;
  EstimatePaperFlow(po, survey.observations, &ignored, &ps);
  ReportOptions ro;
  ro.observations_path = "survey <1>.csv";
  const std::string html = RenderHtmlReport(record, survey.observations, ps.passes, ro);
  if (path_out) {
    *path_out = eocal_test::TempDir() + "/report.html";
    eocal_test::WriteText(*path_out, html);
  }
  return html;
}

// Checks that every element is closed in order (the report is written as well-formed XHTML-style
// markup; void elements are self-closed).
bool TagsBalance(const std::string& html, std::string* error) {
  std::vector<std::string> stack;
  const std::regex tag("<(/?)([a-zA-Z][a-zA-Z0-9]*)([^>]*?)(/?)>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), tag); it != std::sregex_iterator();
       ++it) {
    const std::string closing = (*it)[1], name = (*it)[2], self = (*it)[4];
    if (!self.empty()) continue;
    if (closing.empty()) {
      stack.push_back(name);
    } else {
      if (stack.empty() || stack.back() != name) {
        *error =
            "unexpected </" + name + "> (open: " + (stack.empty() ? "none" : stack.back()) + ")";
        return false;
      }
      stack.pop_back();
    }
  }
  if (!stack.empty()) {
    *error = "unclosed <" + stack.back() + ">";
    return false;
  }
  return true;
}

TEST(Report, IsCompleteSelfContainedAndWellFormed) {
  const std::string html = MakeReport(nullptr);
  for (const char* section :
       {"id=\"parameters\"", "id=\"statistics\"", "id=\"residuals\"", "id=\"sky\"",
        "id=\"convergence\"", "azimuth residual vs azimuth", "azimuth residual vs elevation",
        "elevation residual vs azimuth", "elevation residual vs elevation",
        "paper's flow: RMS per pass", "refinement: cost per solver iteration", "pitch offset d",
        "sky RMS"}) {
    EXPECT_THAT(html, HasSubstr(section));
  }
  EXPECT_THAT(html, HasSubstr("survey &lt;1&gt;.csv"));  // escaped
  EXPECT_THAT(html, HasSubstr("stroke=\"#d62728\""));    // outliers marked
  // Self-contained: no scripts, no external resources.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://www.w3.org/2000/svg") != std::string::npos, true);
  std::string stripped =
      std::regex_replace(html, std::regex("xmlns=\"http://www.w3.org/2000/svg\""), "");
  EXPECT_EQ(stripped.find("http"), std::string::npos);
  std::string error;
  EXPECT_TRUE(TagsBalance(html, &error)) << error;
}

// The verdict is at the top, before the parameters, with the predicted pointing error; an
// unusable record lists its reasons; the angles are in deg with their sigmas in arcsec (one
// unit, as in the terminal and JSON), lengths in the survey's length unit.
TEST(Report, StartsWithTheVerdictAndUsesOneUnitPerQuantity) {
  const std::string html = MakeReport(nullptr);
  const size_t verdict = html.find("id=\"verdict\"");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_LT(verdict, html.find("id=\"parameters\""));
  EXPECT_THAT(html, HasSubstr("<b style=\"font-size:1.2em\">Usable</b>"));
  EXPECT_THAT(html, HasSubstr("predicted pointing error"));
  EXPECT_THAT(html, HasSubstr(" deg</td><td>"));
  EXPECT_THAT(html, HasSubstr(" arcsec</td></tr>"));
  EXPECT_THAT(html, HasSubstr(" m</td><td>"));
  CalibrationRecord record;
  record.usable = false;
  record.unusable_reasons = {"diverged: a <reason>"};
  record.length_unit = "ft";
  const std::string bad = RenderHtmlReport(record, ObservationSet(), {}, ReportOptions());
  EXPECT_THAT(bad, HasSubstr("NOT USABLE"));
  EXPECT_THAT(bad, HasSubstr("diverged: a &lt;reason&gt;"));
  EXPECT_THAT(bad, HasSubstr(" ft</td><td>"));
}

TEST(Report, RendersInHeadlessChromium) {
  const char* candidates[] = {"/usr/bin/chromium", "/usr/bin/chromium-browser"};
  std::string chromium;
  for (const char* c : candidates)
    if (eocal_test::FileExists(c)) chromium = c;
  if (chromium.empty())
    GTEST_SKIP() << "chromium is not installed (EOCAL_EXTRA_DEPS=1 ./scripts/install-deps)";
  std::string path;
  MakeReport(&path);
  const std::string dir = eocal_test::TempDir();
  const std::string png = dir + "/report.png", dom = dir + "/dom.html";
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking"
      " --disable-component-update --disable-sync --user-data-dir=" +
      dir + "/profile";
  ASSERT_EQ(std::system(("timeout 120 " + chromium + flags +
                         " --window-size=1400,2400 --screenshot=" + png + " file://" + path +
                         " >/dev/null 2>&1")
                            .c_str()),
            0);
  ASSERT_EQ(std::system(("timeout 120 " + chromium + flags + " --dump-dom file://" + path + " > " +
                         dom + " 2>/dev/null")
                            .c_str()),
            0);
  std::ifstream shot(png, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(shot)), {});
  ASSERT_GT(bytes.size(), 10000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  std::ifstream in(dom);
  std::string rendered((std::istreambuf_iterator<char>(in)), {});
  // The browser parsed the SVG plots as SVG elements.
  EXPECT_GE(std::count(rendered.begin(), rendered.end(), '<'), 100);
  EXPECT_THAT(rendered, HasSubstr("<svg"));
  EXPECT_THAT(rendered, HasSubstr("<polyline"));
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

using eocal_test::CountOf;

// The large surveys' truth.
Calibration LargeSurveyTruth() {
  return Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25), -0.05,
                                     AzimuthConvention::kNorthClockwise);
}

// What a pointing analyst needs, at 1e5 observations: every outlier drawn in red in every residual
// plot, range residual plots, the terms table, a binned mean, a small file, no repository paths.
TEST(Report, LargeSurveyDrawsEveryOutlierAndStaysSmall) {
  Calibration truth = LargeSurveyTruth();
  truth.range_terms.constant_m = 0.3;
  SimulationOptions sim;
  sim.num_targets = 100000;
  sim.outlier_fraction = 0.005;
  const SimulatedSurvey survey = Simulate(sim, truth);
  CalibrateOptions options;
  options.refine.terms[kTermRC] = true;
  CalibrationRecord record;
  CalibrateSummary summary;
  Calibrate(options, survey.observations, &record, &summary);
  int outliers = 0;
  for (const ObservationResidual& r : record.residuals) outliers += r.outlier;
  ASSERT_GT(outliers, 300);
  PaperFlowPass pass;
  pass.rms_az_deg = 1e-3;
  ReportOptions ro;
  ro.paper_flow_diverged = true;
  const std::string html = RenderHtmlReport(record, survey.observations, {pass, pass}, ro);
  EXPECT_LT(html.size(), 2u << 20);
  // 6 residual plots (4 angle, 2 range) with a red marker per outlier each, and a red circle per
  // outlier in the sky plot.
  EXPECT_EQ(CountOf(html, "fill=\"#d62728\""), 6 * outliers);
  EXPECT_EQ(CountOf(html, "stroke=\"#d62728\""), outliers);
  EXPECT_EQ(CountOf(html, "range residual vs range"), 1);
  EXPECT_EQ(CountOf(html, ">binned mean<"), 6);
  EXPECT_NE(html.find("<td class=\"l\">RC</td>"), std::string::npos);
  EXPECT_NE(html.find("(diverged)"), std::string::npos);
  EXPECT_EQ(html.find("docs/"), std::string::npos);
}

// Beyond 1000 outliers a plot draws an even sample of them and says so; the flow for the
// convergence plot runs on a sample of a set beyond kReportFlowSample, and says so too.
TEST(Report, ManyOutliersAreSampledAndTheCaptionsSaySo) {
  const Calibration truth = LargeSurveyTruth();
  SimulationOptions sim;
  sim.num_targets = 60000;
  sim.outlier_fraction = 0.1;
  const SimulatedSurvey survey = Simulate(sim, truth);
  CalibrationRecord record;
  CalibrateSummary summary;
  Calibrate(CalibrateOptions(), survey.observations, &record, &summary);
  int outliers = 0;
  for (const ObservationResidual& r : record.residuals) outliers += r.outlier;
  ASSERT_GT(outliers, 4000);
  const int step = (outliers + 999) / 1000, drawn = (outliers + step - 1) / step;
  bool diverged = true;
  ReportOptions ro;
  const std::vector<PaperFlowPass> passes =
      PaperFlowForReport(PaperFlowOptions(), survey.observations, &diverged, &ro.paper_flow_note);
  EXPECT_FALSE(passes.empty());
  EXPECT_LE(passes.size(), 300u);
  EXPECT_EQ(ro.paper_flow_note, "the paper's flow on one observation in 3 (20000 of 60000)");
  const std::string html = RenderHtmlReport(record, survey.observations, passes, ro);
  // 6 residual plots with `drawn` red markers each, and as many red circles in the sky plot.
  EXPECT_EQ(CountOf(html, "fill=\"#d62728\""), 6 * drawn);
  EXPECT_EQ(CountOf(html, "stroke=\"#d62728\""), drawn);
  const std::string note = "(one in " + std::to_string(step) + " of the " +
                           std::to_string(outliers) + " outliers drawn)";
  EXPECT_EQ(CountOf(html, note), 2);  // the residual plots' caption and the sky plot's
  EXPECT_NE(html.find(ro.paper_flow_note), std::string::npos);
  EXPECT_LT(html.size(), 2u << 20);
  // Without a range on every other observation, the range plots' own sample is named too.
  ObservationSet mixed = survey.observations;
  for (size_t i = 0; i < mixed.observations.size(); i += 2)
    mixed.observations[i].gimbal_range = std::nan("");
  CalibrationRecord mixed_record;
  Calibrate(CalibrateOptions(), mixed, &mixed_record, &summary);
  int with_range = 0;
  for (size_t i = 1; i < mixed.observations.size(); i += 2)
    with_range += mixed_record.residuals[i].outlier;
  ASSERT_GT(with_range, 1000);
  const std::string mixed_html = RenderHtmlReport(mixed_record, mixed, passes, ro);
  const int range_step = (with_range + 999) / 1000;
  EXPECT_NE(
      mixed_html.find(", in the range plots (one in " + std::to_string(range_step) + " of the " +
                      std::to_string(with_range) + " outliers with a range drawn)"),
      std::string::npos);
  // A smaller set: the flow on every observation, no note.
  SimulationOptions small = sim;
  small.num_targets = 500;
  std::string small_note = "unset";
  PaperFlowForReport(PaperFlowOptions(), Simulate(small, truth).observations, &diverged,
                     &small_note);
  EXPECT_EQ(small_note, "");
}

}  // namespace
}  // namespace eocal
