// eocal batch: the manifest, the run (failures isolated, up-to-date surveys skipped), the summary
// and the drift report; through the library and through the CLI.
#include "eocal/batch.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "batch/batch_internal.h"
#include "eocal/calibration_json.h"
#include "eocal/csv_writer.h"
#include "eocal/error.h"
#include "eocal/simulate.h"
#include "test_support.h"

namespace {

using eocal_test::RunEocal;
using eocal_test::TempDir;
using eocal_test::WriteText;
using ::testing::HasSubstr;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A 300-observation survey with 5% outliers; `roll_deg` is its true roll.
void WriteSurvey(const std::string& path, uint64_t seed, double roll_deg = 0.1) {
  eocal::SimulationOptions so;
  so.num_targets = 300;
  so.outlier_fraction = 0.05;
  so.seed = seed;
  const eocal::Calibration truth = eocal::Calibration::FromParameters(
      {roll_deg, -0.2, 12.0}, {0.15, -0.1, 0.25}, -0.05, eocal::AzimuthConvention::kNorthClockwise);
  eocal::WriteObservationsCsv(path, eocal::Simulate(so, truth).observations, {});
}

// 100 surveys, 3 broken: a missing file, a bad number, every target on one line (colinear).
std::string MakeBatchOf100(const std::string& dir) {
  ::mkdir((dir + "/s").c_str(), 0755);
  std::string manifest = "observations,name,label\n";
  for (int i = 0; i < 100; ++i) {
    const std::string file = "s/survey" + std::to_string(i) + ".csv";
    char label[32];
    std::snprintf(label, sizeof(label), "2026-%02d-%02d", 1 + i / 28, 1 + i % 28);
    manifest += file + ",run" + std::to_string(i) + "," + label + "\n";
    if (i == 10) continue;  // missing
    if (i == 20) {
      WriteText(dir + "/" + file,
                "gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,ref_range_m\n"
                "10,5,10,5,100\n20,5,20,x5,100\n30,5,30,5,100\n");
      continue;
    }
    if (i == 30) {  // all targets along one line through the origin: no rotation about it
      std::string text =
          "gimbal_az_deg,gimbal_el_deg,gimbal_range_m,ref_az_deg,ref_el_deg,ref_range_m\n";
      for (int k = 1; k <= 10; ++k)
        text += "45,10," + std::to_string(100 * k) + ",45,10," + std::to_string(100 * k) + "\n";
      WriteText(dir + "/" + file, text);
      continue;
    }
    WriteSurvey(dir + "/" + file, 100 + i);
  }
  WriteText(dir + "/manifest.csv", manifest);
  return dir + "/manifest.csv";
}

TEST(BatchTest, HundredSurveysWithThreeBrokenWriteNinetySevenAndThreeErrorRows) {
  const std::string dir = TempDir();
  const std::string manifest = MakeBatchOf100(dir);
  ::mkdir((dir + "/out").c_str(), 0755);
  const auto r =
      RunEocal("batch --manifest=" + manifest + " --output_dir=" + dir + "/out --residuals=false");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("100 surveys: 97 calibrated, 0 up to date, 3 failed"));
  int written = 0;
  for (int i = 0; i < 100; ++i)
    written += eocal_test::FileExists(dir + "/out/run" + std::to_string(i) + ".json");
  EXPECT_EQ(written, 97);
  const nlohmann::json summary = nlohmann::json::parse(ReadText(dir + "/out/summary.json"));
  ASSERT_EQ(summary["surveys"].size(), 100u);
  EXPECT_EQ(summary["num_failed"], 3);
  for (int i : {10, 20, 30}) {
    const auto& row = summary["surveys"][i];
    EXPECT_EQ(row["status"], "failed") << i;
    EXPECT_FALSE(eocal_test::FileExists(dir + "/out/run" + std::to_string(i) + ".json"));
  }
  EXPECT_THAT(summary["surveys"][10]["error"].get<std::string>(), HasSubstr("survey10.csv"));
  // The bad number: file, line and column.
  EXPECT_THAT(summary["surveys"][20]["error"].get<std::string>(), HasSubstr("survey20.csv:3:"));
  EXPECT_FALSE(summary["surveys"][30]["error"].get<std::string>().empty());
  // A good row: its parameters are those of its calibration file.
  const eocal::CalibrationRecord rec = eocal::ReadCalibrationJson(dir + "/out/run5.json");
  EXPECT_NEAR(summary["surveys"][5]["parameters"]["roll_deg"].get<double>(),
              rec.calibration.Euler().roll_deg, 1e-12);
  EXPECT_NEAR(rec.calibration.Euler().roll_deg, 0.1, 0.002);
  // The streamed JSON is what a JSON library would write for the same document.
  const std::string text = ReadText(dir + "/out/summary.json");
  EXPECT_EQ(text, nlohmann::json::parse(text).dump(2) + "\n");
  // The CSV has a header and one line per survey.
  const std::string csv = ReadText(dir + "/out/summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 101);
  EXPECT_TRUE(eocal_test::FileExists(dir + "/out/drift.html"));
}

TEST(BatchTest, UpToDateSurveysAreSkippedUnlessForced) {
  const std::string dir = TempDir();
  WriteSurvey(dir + "/a.csv", 1);
  WriteSurvey(dir + "/b.csv", 2);
  ::mkdir((dir + "/out").c_str(), 0755);
  const std::string cmd = "batch --output_dir=" + dir + "/out " + dir + "/a.csv " + dir + "/b.csv";
  auto r = RunEocal(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 calibrated, 0 up to date"));
  r = RunEocal(cmd);
  EXPECT_THAT(r.output, HasSubstr("0 calibrated, 2 up to date"));
  // The skipped rows are read back from the calibrations.
  const nlohmann::json s = nlohmann::json::parse(ReadText(dir + "/out/summary.json"));
  EXPECT_NEAR(s["surveys"][0]["parameters"]["roll_deg"].get<double>(), 0.1, 0.002);
  // A newer input is calibrated again.
  sleep(1);
  WriteSurvey(dir + "/b.csv", 3);
  r = RunEocal(cmd);
  EXPECT_THAT(r.output, HasSubstr("1 calibrated, 1 up to date"));
  r = RunEocal(cmd + " --force");
  EXPECT_THAT(r.output, HasSubstr("2 calibrated, 0 up to date"));
}

// An earlier result is reused only when its input (path, size, content) and every option that
// changes the result are the same, by this eocal: not by the files' times (issue 26, 5).
TEST(BatchTest, AStaleResultIsNeverReused) {
  const std::string dir = TempDir();
  WriteSurvey(dir + "/a.csv", 1);
  WriteSurvey(dir + "/other.csv", 2);
  ::mkdir((dir + "/out").c_str(), 0755);
  const std::string cmd = "batch --output_dir=" + dir + "/out " + dir + "/a.csv";
  ASSERT_EQ(RunEocal(cmd).exit_code, 0);
  EXPECT_THAT(RunEocal(cmd).output, HasSubstr("0 calibrated, 1 up to date"));
  for (const std::string flags : {"--method=svd", "--terms=CA,NPAE --loss=none", "--azimuth=x_ccw",
                                  "--noresiduals", "--sigma_arcsec=3", "--format=csv"}) {
    // Each option that changes the result makes the survey run again, and says why.
    const auto r = RunEocal(cmd + " " + flags);
    EXPECT_THAT(r.output, HasSubstr("1 calibrated, 0 up to date")) << flags << r.output;
    EXPECT_THAT(r.output, HasSubstr("survey a calibrated again: ")) << flags;
    ASSERT_EQ(RunEocal(cmd).exit_code, 0);  // back to the defaults
  }
  // Another content with the old time (cp -p, rsync, tar), and a result from the future.
  ASSERT_EQ(std::system(("cp -p " + dir + "/other.csv " + dir + "/a.csv && touch -d 2037-01-01 " +
                         dir + "/out/a.json")
                            .c_str()),
            0);
  auto r = RunEocal(cmd);
  EXPECT_THAT(r.output, HasSubstr("survey a calibrated again: the input file changed"));
  // A manifest row now naming another file.
  WriteText(dir + "/m.csv", "observations,name\nother.csv,a\n");
  r = RunEocal("batch --output_dir=" + dir + "/out --manifest=" + dir + "/m.csv");
  EXPECT_THAT(r.output, HasSubstr("survey a calibrated again: the survey's file is now"));
  EXPECT_THAT(RunEocal("batch --output_dir=" + dir + "/out --manifest=" + dir + "/m.csv").output,
              HasSubstr("0 calibrated, 1 up to date"));
}

// Two batches into one output directory: the second fails at once, naming the first's lock, and
// writes nothing (issue 26, 6).
TEST(BatchTest, ASecondBatchIntoTheSameDirectoryFails) {
  const std::string dir = TempDir();
  WriteSurvey(dir + "/a.csv", 1);
  ::mkdir((dir + "/out").c_str(), 0755);
  {
    const eocal::BatchDirectoryLock first(dir + "/out");
    const auto r = RunEocal("batch --output_dir=" + dir + "/out " + dir + "/a.csv");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr("another eocal batch is writing into"));
    EXPECT_FALSE(eocal_test::FileExists(dir + "/out/a.json"));
    EXPECT_FALSE(eocal_test::FileExists(dir + "/out/summary.csv"));
    EXPECT_THROW(eocal::BatchDirectoryLock(dir + "/out"), eocal::Error);
  }
  EXPECT_EQ(RunEocal("batch --output_dir=" + dir + "/out " + dir + "/a.csv").exit_code, 0);
  // The lock file is the batch's own: a symlink in its place is refused, not followed.
  const std::string other = TempDir();
  ::unlink((dir + "/out/.eocal-batch.lock").c_str());
  ASSERT_EQ(::symlink((other + "/elsewhere").c_str(), (dir + "/out/.eocal-batch.lock").c_str()), 0);
  const auto r = RunEocal("batch --output_dir=" + dir + "/out " + dir + "/a.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("it is a symlink"));
  EXPECT_FALSE(eocal_test::FileExists(other + "/elsewhere"));
}

// The names the batch derives (NAME.json, summary.csv, ...) are never written through a link it
// did not make, and no output of the batch is another survey's input (issue 26, 2 and 3).
TEST(BatchTest, NoOutputThroughALinkOrOverAnInput) {
  const std::string dir = TempDir(), elsewhere = TempDir();
  ::mkdir((dir + "/vic").c_str(), 0755);
  ::mkdir((dir + "/out").c_str(), 0755);
  WriteSurvey(dir + "/n1.csv", 1);
  WriteSurvey(dir + "/vic/n2.csv", 2);
  const std::string n2 = ReadText(dir + "/vic/n2.csv");
  WriteText(dir + "/m.csv", "observations,name\nn1.csv,n1\nvic/n2.csv,n2\n");
  const std::string cmd = "batch --output_dir=" + dir + "/out --manifest=" + dir + "/m.csv";
  auto refused = [&](const std::string& what) {
    const auto r = RunEocal(cmd);
    EXPECT_EQ(r.exit_code, 1) << what << r.output;
    EXPECT_EQ(ReadText(dir + "/vic/n2.csv"), n2) << what;
    EXPECT_FALSE(eocal_test::FileExists(dir + "/out/n2.json")) << what;
    return r.output;
  };
  // A link in the output directory to another survey's input.
  ASSERT_EQ(::symlink("../vic/n2.csv", (dir + "/out/n1.json").c_str()), 0);
  EXPECT_THAT(refused("symlink to an input"), HasSubstr("n1.json is a symlink"));
  ::unlink((dir + "/out/n1.json").c_str());
  // The same through a hard link.
  ASSERT_EQ(::link((dir + "/vic/n2.csv").c_str(), (dir + "/out/n1.json").c_str()), 0);
  EXPECT_THAT(refused("hard link to an input"), HasSubstr("is the same file as"));
  ::unlink((dir + "/out/n1.json").c_str());
  // A pre-placed link to a file elsewhere, and a summary.csv link out of the directory.
  WriteText(elsewhere + "/file", "keep\n");
  ASSERT_EQ(::symlink((elsewhere + "/file").c_str(), (dir + "/out/n1.json").c_str()), 0);
  EXPECT_THAT(refused("link elsewhere"), HasSubstr("is a symlink"));
  EXPECT_EQ(ReadText(elsewhere + "/file"), "keep\n");
  ::unlink((dir + "/out/n1.json").c_str());
  ASSERT_EQ(::symlink((elsewhere + "/summary").c_str(), (dir + "/out/summary.csv").c_str()), 0);
  EXPECT_THAT(refused("summary link"), HasSubstr("summary.csv is a symlink"));
  EXPECT_FALSE(eocal_test::FileExists(elsewhere + "/summary"));
  ::unlink((dir + "/out/summary.csv").c_str());
  EXPECT_EQ(RunEocal(cmd).exit_code, 0);
}

// A FIFO with no writer in a manifest fails its row at once; the others run (issue 26, 12).
TEST(BatchTest, AFifoFailsItsRowAndTheOthersRun) {
  const std::string dir = TempDir();
  ::mkdir((dir + "/out").c_str(), 0755);
  WriteSurvey(dir + "/a.csv", 1);
  ASSERT_EQ(::mkfifo((dir + "/fifo.csv").c_str(), 0644), 0);
  WriteText(dir + "/m.csv", "observations,name\nfifo.csv,f\na.csv,a\n");
  const auto r = RunEocal("batch --output_dir=" + dir + "/out --manifest=" + dir + "/m.csv");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_THAT(r.output, HasSubstr("survey f failed"));
  EXPECT_THAT(r.output, HasSubstr("not a regular file"));
  EXPECT_TRUE(eocal_test::FileExists(dir + "/out/a.json"));
}

// What a killed batch left (NAME.json.tmp.XXXXXX) is removed by the next; others' files stay.
TEST(BatchTest, TheNextBatchRemovesAKilledOnesTemporaries) {
  const std::string dir = TempDir();
  ::mkdir((dir + "/out").c_str(), 0755);
  WriteSurvey(dir + "/a.csv", 1);
  for (const char* name : {"a.json.tmp.Ab12Cd", "summary.csv.tmp.xYz789", "mine.txt.tmp.abcdef"})
    WriteText(dir + "/out/" + name, "partial\n");
  ASSERT_EQ(RunEocal("batch --output_dir=" + dir + "/out " + dir + "/a.csv").exit_code, 0);
  EXPECT_FALSE(eocal_test::FileExists(dir + "/out/a.json.tmp.Ab12Cd"));
  EXPECT_FALSE(eocal_test::FileExists(dir + "/out/summary.csv.tmp.xYz789"));
  EXPECT_TRUE(eocal_test::FileExists(dir + "/out/mine.txt.tmp.abcdef"));
}

TEST(BatchTest, ManifestErrorsNameTheFileLineAndColumn) {
  const std::string dir = TempDir();
  eocal::BatchSurvey defaults;
  auto error_of = [&](const std::string& text) -> std::string {
    WriteText(dir + "/m.csv", text);
    try {
      eocal::ReadBatchManifest(dir + "/m.csv", defaults);
    } catch (const eocal::Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_THAT(error_of("observations,sigma_arcsek\na.csv,3\n"),
              HasSubstr("m.csv:1:1: unknown manifest column 'sigma_arcsek'"));
  EXPECT_THAT(error_of("observations,sigma_arcsec\na.csv,3x\n"), HasSubstr("m.csv:2:7:"));
  EXPECT_THAT(error_of("observations,terms\na.csv,\"CA,IA\"\n"), HasSubstr("m.csv:2:7:"));
  EXPECT_THAT(error_of("observations\na/s.csv\nb/s.csv\n"),
              HasSubstr("m.csv:3:1: survey name 's' is also that of line 2"));
  EXPECT_THAT(error_of("observations,label\na.csv,13/12/2026\n"), HasSubstr("ISO 8601"));
  EXPECT_THAT(error_of("observations,method,loss\na.csv,svd,huber\n"),
              HasSubstr("m.csv:2:11: column loss has no effect with method svd"));
  EXPECT_THAT(error_of("observations,loss,refit\na.csv,none,false\n"),
              HasSubstr("m.csv:2:12: column refit has no effect with loss none"));
  EXPECT_THAT(error_of("observations,threads\na.csv,2\n"),
              HasSubstr("m.csv:1:1: threads is not a manifest column"));
  EXPECT_THAT(error_of("observations,name\na.csv,../x\n"), HasSubstr("cannot name"));
}

TEST(BatchTest, ManifestOverridesTheDefaultsPerSurvey) {
  const std::string dir = TempDir();
  WriteText(dir + "/m.csv",
            "observations,name,azimuth,terms,sigma_arcsec,station,use_ranges\n"
            "a.csv,,x_ccw,,2,,\n"
            "/abs/b.csv,bee,,\"CA,NPAE\",,\"45,7,100\",false\n");
  eocal::BatchSurvey defaults;
  defaults.calibrate.refine.sigma_arcsec = 7;
  const auto surveys = eocal::ReadBatchManifest(dir + "/m.csv", defaults);
  ASSERT_EQ(surveys.size(), 2u);
  EXPECT_EQ(surveys[0].name, "a");
  EXPECT_EQ(surveys[0].observations_path, dir + "/a.csv");  // relative to the manifest
  EXPECT_EQ(surveys[0].read.convention, eocal::AzimuthConvention::kXCounterClockwise);
  EXPECT_EQ(surveys[0].calibrate.refine.sigma_arcsec, 2);
  EXPECT_EQ(surveys[1].name, "bee");
  EXPECT_EQ(surveys[1].observations_path, "/abs/b.csv");
  EXPECT_EQ(surveys[1].calibrate.refine.sigma_arcsec, 7);  // the default
  EXPECT_TRUE(surveys[1].calibrate.refine.terms[eocal::kTermCA]);
  EXPECT_TRUE(surveys[1].calibrate.refine.terms[eocal::kTermNPAE]);
  EXPECT_FALSE(surveys[1].calibrate.refine.use_ranges);
  ASSERT_TRUE(surveys[1].read.station.has_value());
  EXPECT_EQ(surveys[1].read.station->lat_deg, 45);
}

TEST(BatchTest, ShardsPartitionTheSurveys) {
  std::vector<eocal::BatchSurvey> all(10);
  for (int i = 0; i < 10; ++i) all[i].name = std::to_string(i);
  int total = 0;
  for (int k = 0; k < 3; ++k) {
    const auto shard = eocal::ShardOf(all, k, 3);
    for (size_t j = 0; j < shard.size(); ++j) EXPECT_EQ(shard[j].name, std::to_string(k + 3 * j));
    total += static_cast<int>(shard.size());
  }
  EXPECT_EQ(total, 10);
  EXPECT_THROW(eocal::ShardOf(all, 3, 3), eocal::Error);
}

TEST(BatchTest, LabelsAreIso8601) {
  using eocal::internal::DaysOfLabel;
  EXPECT_EQ(DaysOfLabel("1970-01-01"), 0.0);
  EXPECT_EQ(DaysOfLabel("2000-03-01"), 11017.0);
  EXPECT_NEAR(DaysOfLabel("2026-12-13T12:00Z"), DaysOfLabel("2026-12-13") + 0.5, 1e-9);
  EXPECT_NEAR(DaysOfLabel("2026-12-13T14:00:00+02:00"), DaysOfLabel("2026-12-13T12:00"), 1e-9);
  EXPECT_NEAR(DaysOfLabel("2026-12-13 06:30:30.5"), DaysOfLabel("2026-12-13") + 23430.5 / 86400,
              1e-9);
  for (const char* bad : {"2026-13-01", "2026-12-1", "26-12-13", "2026-12-13T25:00",
                          "2026-12-13T12", "2026-12-13X", "2026-12-13T12:00+1"})
    EXPECT_THROW(DaysOfLabel(bad), eocal::Error) << bad;
  for (const char* bad : {"2026-02-30", "2023-02-29", "2026-04-31", "2026-12-13T21:05+25:00",
                          "2026-12-13T21:05-12:60"})
    EXPECT_THROW(eocal::internal::DaysOfLabel(bad), eocal::Error) << bad;
  EXPECT_NO_THROW(eocal::internal::DaysOfLabel("2024-02-29"));
  EXPECT_NO_THROW(eocal::internal::DaysOfLabel("2026-12-13T21:05+14:00"));
}

TEST(BatchTest, DriftFlagsAStepBeyondThreeCombinedSigmas) {
  eocal::BatchSummary summary;
  const char* labels[] = {"2026-01-03", "2026-01-01", "2026-01-02", "2026-01-04"};
  const double roll[] = {0.1 + 10.0 / 3600, 0.1, 0.1 + 1.0 / 3600, 0.1 + 10.5 / 3600};
  for (int i = 0; i < 4; ++i) {
    eocal::BatchRow row;
    row.status = eocal::BatchStatus::kCalibrated;
    row.label = labels[i];
    row.parameters[eocal::kRoll] = roll[i];
    row.sigma[eocal::kRoll].value = 1.0 / 3600;  // 1 arcsec each: combined 1.41 arcsec
    summary.rows.push_back(row);
  }
  // In time order: 0.1, +1", +10" (a 9" step: flagged), +10.5" (0.5": not flagged). With the
  // jump as a level shift, the trend is the mean rate of the two other steps, 0.75"/day, and
  // the step beyond it 9 - 0.75 = 8.25".
  eocal::DriftOptions fixed;
  fixed.flag_sigmas = 3.0;
  const eocal::DriftAnalysis a = eocal::AnalyzeDrift(summary, fixed);
  ASSERT_EQ(a.flags.size(), 1u);
  const eocal::DriftFlag& f = a.flags[0];
  EXPECT_EQ(f.parameter, "roll");
  EXPECT_EQ(f.from, "2026-01-02");
  EXPECT_EQ(f.to, "2026-01-03");
  EXPECT_EQ(f.unit, "arcsec");
  EXPECT_NEAR(f.difference, 9.0 - 0.75, 1e-9);
  EXPECT_NEAR(f.combined_sigma, std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(a.trends[0].rate_per_day, 0.75, 1e-9);
  EXPECT_EQ(a.num_tests, 3);
  const std::string html = eocal::RenderDriftReport(summary, fixed);
  EXPECT_THAT(html, HasSubstr("<svg"));
  EXPECT_THAT(html, HasSubstr("Steps beyond the trend (1 of 3 tested)"));
}

// A slow linear drift is a trend, not a series of steps; a real jump on top of it is the one
// flagged step, first; the family-wise threshold keeps a long drift-free series clean; failed
// surveys are listed.
TEST(BatchTest, DriftSeparatesATrendFromAJump) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  eocal::BatchSummary summary;
  for (int d = 0; d < 60; ++d) {
    eocal::BatchRow row;
    row.status = eocal::BatchStatus::kCalibrated;
    char label[16];
    std::snprintf(label, sizeof(label), "2026-%02d-%02d", 1 + d / 28, 1 + d % 28);
    row.label = label;
    const double arcsec = 0.5 * d + (d >= 40 ? 30.0 : 0.0) + noise(rng);  // 0.5"/day, a 30" jump
    row.parameters[eocal::kRoll] = 0.1 + arcsec / 3600;
    row.sigma[eocal::kRoll].value = 1.0 / 3600;
    for (int k = 1; k < eocal::kNumParameters; ++k) {
      row.parameters[k] = noise(rng) * 1e-4;
      row.sigma[k].value = 1e-4;
    }
    summary.rows.push_back(row);
  }
  eocal::BatchRow failed;
  failed.name = "n61";
  failed.error = "n61.csv:3:2: 'x' is not a number";
  summary.rows.push_back(failed);
  const eocal::DriftAnalysis a = eocal::AnalyzeDrift(summary, {});
  EXPECT_EQ(a.num_tests, 7 * 59);
  EXPECT_GT(a.critical_value, 3.5);  // Sidak over 413 tests at 0.05: 3.84
  ASSERT_GE(a.flags.size(), 1u);
  EXPECT_EQ(a.flags[0].parameter, "roll");
  EXPECT_NEAR(a.flags[0].difference, 30.0, 5.0);
  EXPECT_EQ(a.flags.size(), 1u) << a.flags[1].parameter << " " << a.flags[1].to;
  EXPECT_NEAR(a.trends[0].rate_per_day, 0.5, 0.05);
  EXPECT_LT(std::abs(a.trends[1].rate_per_day), 4 * a.trends[1].rate_sigma);
  ASSERT_EQ(a.failed.size(), 1u);
  EXPECT_THAT(eocal::RenderDriftReport(summary, {}), HasSubstr("Failed surveys (1, left out)"));
}

TEST(BatchTest, CliUsageErrors) {
  const std::string dir = TempDir();
  EXPECT_EQ(RunEocal("batch --output_dir=" + dir).exit_code, 2);  // no surveys
  EXPECT_EQ(RunEocal("batch " + dir + "/a.csv").exit_code, 2);    // no --output_dir
  EXPECT_EQ(RunEocal("batch --output_dir=" + dir + " --shard=3/3 a.csv").exit_code, 2);
  const auto r = RunEocal("batch --output_dir=" + dir + " '" + dir + "/nothing*.csv'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("no file matches"));
  // A flag the method of a manifest row does not use is a usage error naming the row.
  WriteText(dir + "/m.csv", "observations,method\na.csv,svd\n");
  const auto ignored =
      RunEocal("batch --output_dir=" + dir + " --manifest=" + dir + "/m.csv --sigma_arcsec=3");
  EXPECT_EQ(ignored.exit_code, 2);
  EXPECT_THAT(ignored.output, HasSubstr("m.csv:2"));
  // So is a batch flag that a row's own option takes the effect from (loss none: no scale).
  WriteText(dir + "/robust.csv", "observations,loss\na.csv,none\n");
  const auto no_loss = RunEocal("batch --output_dir=" + dir + " --manifest=" + dir +
                                "/robust.csv --loss_scale_arcsec=10");
  EXPECT_EQ(no_loss.exit_code, 2);
  EXPECT_THAT(no_loss.output, HasSubstr("--loss_scale_arcsec has no effect with --loss=none"));
  EXPECT_THAT(no_loss.output, HasSubstr("robust.csv:2"));
  // A missing output directory is created with its parents (as mkdir -p)...
  std::filesystem::copy_file(eocal_test::DataPath("paper_example.csv"), dir + "/ok.csv");
  const auto missing =
      RunEocal("batch --azimuth=x_ccw --output_dir=" + dir + "/new/deeper " + dir + "/ok.csv");
  EXPECT_EQ(missing.exit_code, 0) << missing.output;
  EXPECT_TRUE(eocal_test::FileExists(dir + "/new/deeper/ok.json"));
  // ...but one that cannot be is an error naming it.
  WriteText(dir + "/plain", "");
  const auto blocked = RunEocal("batch --output_dir=" + dir + "/plain/sub " + dir + "/ok.csv");
  EXPECT_EQ(blocked.exit_code, 1);
  EXPECT_THAT(blocked.output, HasSubstr("plain/sub cannot be used: Not a directory"));
}

}  // namespace

namespace {

// The batch's own outputs are no survey's: "summary" and "drift" (and a shard's) are reserved
// names, and a re-run of `eocal batch --output_dir=DIR 'DIR/*.csv'` leaves its earlier summary
// out of the surveys (with a note) instead of reading it as a survey and then replacing it.
TEST(BatchTest, TheBatchsOwnOutputsAreNoSurveys) {
  EXPECT_TRUE(eocal::IsReservedBatchName("summary"));
  EXPECT_TRUE(eocal::IsReservedBatchName("drift"));
  EXPECT_TRUE(eocal::IsReservedBatchName("summary.3-of-16"));
  EXPECT_FALSE(eocal::IsReservedBatchName("summary_2026"));
  EXPECT_FALSE(eocal::IsReservedBatchName("summary.3-of-"));
  EXPECT_FALSE(eocal::IsReservedBatchName("summary.-of-4"));
  EXPECT_FALSE(eocal::IsReservedBatchName("drifts"));
  EXPECT_EQ(eocal::BatchOutputPathsOf("d", ".1-of-2").summary_json, "d/summary.1-of-2.json");

  const std::string dir = TempDir();
  WriteSurvey(dir + "/a.csv", 1);
  WriteSurvey(dir + "/b.csv", 2);
  const std::string run = "batch --output_dir=" + dir + " '" + dir + "/*.csv'";
  ASSERT_EQ(RunEocal(run).exit_code, 0);
  const std::string summary = ReadText(dir + "/summary.csv");
  ASSERT_THAT(summary, HasSubstr("\na,"));
  const auto again = RunEocal(run);
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("summary of an earlier batch: not a survey"));
  EXPECT_THAT(again.output, HasSubstr("2 surveys: 0 calibrated, 2 up to date"));
  // A file named summary.csv given as a survey is an error before any work.
  const auto named =
      RunEocal("batch --output_dir=" + dir + " " + dir + "/a.csv " + dir + "/summary.csv");
  EXPECT_EQ(named.exit_code, 1);
  EXPECT_THAT(named.output, HasSubstr("cannot be named 'summary'"));
  EXPECT_EQ(ReadText(dir + "/summary.csv").substr(0, 40), summary.substr(0, 40));
  // And so is a manifest's name.
  WriteText(dir + "/m.csv", "observations,name\na.csv,drift\n");
  const auto manifest = RunEocal("batch --output_dir=" + dir + " --manifest=" + dir + "/m.csv");
  EXPECT_EQ(manifest.exit_code, 1);
  EXPECT_THAT(manifest.output, HasSubstr("m.csv:2"));
  EXPECT_THAT(manifest.output, HasSubstr("cannot be named 'drift'"));
}

}  // namespace
