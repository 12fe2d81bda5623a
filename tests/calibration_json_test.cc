#include "eocal/calibration_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "eocal/csv_reader.h"
#include "eocal/version.h"
#include "test_support.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

// The JSON library is private to eocal: the tests go through the text.
nlohmann::ordered_json CalibrationRecordToJson(const CalibrationRecord& r) {
  return nlohmann::ordered_json::parse(FormatCalibrationJson(r));
}
CalibrationRecord CalibrationRecordFromJson(const nlohmann::ordered_json& j,
                                            const std::string& source) {
  return ParseCalibrationJson(j.dump(), source);
}

CalibrationRecord SampleRecord() {
  CalibrationRecord r;
  r.method = "paper";
  r.calibration = Calibration::FromParameters({0.1, -0.2, 33.0}, Eigen::Vector3d(0.5, -0.25, 1.5),
                                              -0.03, AzimuthConvention::kXCounterClockwise);
  r.num_observations = 2;
  r.rms_az_deg = 1e-3;
  r.rms_el_deg = 2e-3;
  r.iterations.push_back(PaperFlowPass{1, 2, 3, 4});
  r.has_sigma = true;
  r.sigma[kRoll].value = 0.01;
  r.sigma[kTz].reason = "not determined";
  r.residuals.push_back(ObservationResidual{0.1, -0.2, 0.0, false});
  r.residuals.push_back(ObservationResidual{0.3, 0.4, 0.0, true});
  r.residual_ids.push_back("A");
  r.residual_ids.push_back("B");
  return r;
}

TEST(CalibrationJson, HasTheConventionKeys) {
  const nlohmann::ordered_json j = CalibrationRecordToJson(SampleRecord());
  for (const char* key :
       {"format", "method", "azimuth_convention", "rotation_matrix", "euler_xyz_deg",
        "inverse_euler_xyz_deg", "translation", "pitch_offset_deg", "num_observations",
        "rms_az_deg", "rms_el_deg", "iterations", "sigma", "residuals"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["format"], "eocal-calibration-1");
  EXPECT_EQ(j["azimuth_convention"], "x_ccw");
  EXPECT_TRUE(j["sigma"]["tz"].is_null());
  EXPECT_EQ(j["sigma_null_reasons"]["tz"], "not determined");
  EXPECT_DOUBLE_EQ(j["sigma"]["roll_deg"].get<double>(), 0.01);
  EXPECT_EQ(j["residuals"][1]["outlier"], true);
  EXPECT_EQ(j["iterations"][0]["offset_deg"], 4.0);
  EXPECT_NEAR(j["euler_xyz_deg"]["yaw"].get<double>(), 33.0, 1e-12);
}

TEST(CalibrationJson, WriteReadRoundTrip) {
  const std::string path = eocal_test::TempDir() + "/cal.json";
  const CalibrationRecord r = SampleRecord();
  WriteCalibrationJson(path, r);
  const CalibrationRecord back = ReadCalibrationJson(path);
  EXPECT_LT((back.calibration.local_from_gimbal - r.calibration.local_from_gimbal).norm(), 1e-15);
  EXPECT_EQ(back.calibration.translation_in_gimbal, r.calibration.translation_in_gimbal);
  EXPECT_EQ(back.calibration.pitch_offset_deg, r.calibration.pitch_offset_deg);
  EXPECT_EQ(back.calibration.convention, AzimuthConvention::kXCounterClockwise);
  EXPECT_EQ(back.method, "paper");
  EXPECT_TRUE(back.has_sigma);
  ASSERT_TRUE(back.sigma[kRoll].value.has_value());
  EXPECT_FALSE(back.sigma[kTz].value.has_value());
}

TEST(CalibrationJson, SyntaxErrorsGiveLineAndColumn) {
  try {
    ParseCalibrationJson("{\n  \"format\": \"eocal-calibration-1\",\n  \"method\" \"svd\"\n}\n",
                         "cal.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.where().line, 3);
    EXPECT_GT(e.where().column, 1);
    EXPECT_THAT(std::string(e.what()), HasSubstr("cal.json:3:"));
  }
}

TEST(CalibrationJson, NumberOverflowIsAnErrorNotACrash) {
  // Found by fuzz/json_fuzzer: nlohmann throws out_of_range (not parse_error) for 1e9999.
  EXPECT_THROW(ParseCalibrationJson("{\"format\": 1.5e8904}", "cal.json"), Error);
}

TEST(CalibrationJson, SemanticErrorsNameTheKey) {
  nlohmann::ordered_json j = CalibrationRecordToJson(SampleRecord());
  j.erase("translation");
  EXPECT_THROW(
      {
        try {
          CalibrationRecordFromJson(j, "cal.json");
        } catch (const Error& e) {
          EXPECT_THAT(std::string(e.what()), HasSubstr("missing key 'translation'"));
          throw;
        }
      },
      Error);
  j = CalibrationRecordToJson(SampleRecord());
  j["rotation_matrix"][0][0] = 2.0;
  EXPECT_THROW(CalibrationRecordFromJson(j, "cal.json"), Error);
  j = CalibrationRecordToJson(SampleRecord());
  j["azimuth_convention"] = "south";
  EXPECT_THROW(CalibrationRecordFromJson(j, "cal.json"), Error);
  j = CalibrationRecordToJson(SampleRecord());
  j["format"] = "other";
  EXPECT_THROW(CalibrationRecordFromJson(j, "cal.json"), Error);
  EXPECT_THROW(ParseCalibrationJson("[1,2]", "cal.json"), Error);
}

TEST(CalibrationJson, EveryTermKindRoundTripsWithItsUnit) {
  CalibrationRecord r = SampleRecord();
  r.calibration.convention = AzimuthConvention::kNorthClockwise;
  const double values[kNumTerms] = {5.95, -3.47, 1.25, -0.5, 0.012, 35.0};
  for (int k = 0; k < kNumTerms; ++k) {
    TermEstimate t;
    t.term = k;
    t.value = values[k];
    if (k != kTermTF) t.sigma.value = 0.1 * (k + 1);
    if (k == kTermTF) t.sigma.reason = "not determined by the data";
    r.terms.push_back(t);
  }
  r.calibration.terms.arcsec = {5.95, -3.47, 1.25, -0.5};
  r.calibration.range_terms.constant_m = 0.012;
  r.calibration.range_terms.scale_ppm = 35.0;
  const nlohmann::ordered_json j = CalibrationRecordToJson(r);
  // Units in the keys: arcsec for the axis terms, m for RC, ppm for RS.
  EXPECT_DOUBLE_EQ(j["terms"]["CA"]["value_arcsec"].get<double>(), 5.95);
  EXPECT_DOUBLE_EQ(j["terms"]["RC"]["value_m"].get<double>(), 0.012);
  EXPECT_DOUBLE_EQ(j["terms"]["RC"]["sigma_m"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["terms"]["RS"]["value_ppm"].get<double>(), 35.0);
  EXPECT_DOUBLE_EQ(j["terms"]["RS"]["sigma_ppm"].get<double>(), 0.6);
  EXPECT_TRUE(j["terms"]["TF"]["sigma_arcsec"].is_null());
  EXPECT_EQ(j["terms"]["TF"]["sigma_null_reason"], "not determined by the data");
  EXPECT_NEAR(j["terms"]["CA"]["t_statistic"].get<double>(), 59.5, 1e-9);
  const CalibrationRecord back = ParseCalibrationJson(j.dump(), "cal.json");
  ASSERT_EQ(back.terms.size(), static_cast<size_t>(kNumTerms));
  for (int k = 0; k < kNumTerms; ++k) {
    EXPECT_EQ(back.terms[k].term, k);
    EXPECT_DOUBLE_EQ(back.terms[k].value, values[k]) << TermName(k);
    EXPECT_EQ(back.terms[k].sigma.value.has_value(), k != kTermTF) << TermName(k);
  }
  EXPECT_DOUBLE_EQ(back.calibration.terms.arcsec[kNPAE], -3.47);
  EXPECT_DOUBLE_EQ(back.calibration.range_terms.constant_m, 0.012);
  EXPECT_DOUBLE_EQ(back.calibration.range_terms.scale_ppm, 35.0);
}

TEST(CalibrationJson, RecordsTheVersionAndTheTypedRefinement) {
  CalibrationRecord r = SampleRecord();
  r.method = "ceres";
  r.refinement = RefinementRecord();
  r.refinement->loss = "cauchy";
  r.refinement->summary.iteration_costs = {10.0, 2.0, 1.5};
  r.refinement->summary.phase_seconds = {{"solve", 0.25}};
  r.refinement->summary.rank = 6;
  r.refinement->summary.num_free_parameters = 7;
  r.refinement->summary.undetermined = {"combination +1.00 tx"};
  r.refinement->correlation.setIdentity();
  const nlohmann::ordered_json j = CalibrationRecordToJson(r);
  EXPECT_EQ(j["eocal_version"], kVersion);
  EXPECT_EQ(j["refinement"]["loss"], "cauchy");
  EXPECT_EQ(j["refinement"]["iteration_costs"].size(), 3u);
  EXPECT_DOUBLE_EQ(j["refinement"]["phase_seconds"]["solve"].get<double>(), 0.25);
  EXPECT_FALSE(j["identifiability"]["determined"].get<bool>());
  EXPECT_DOUBLE_EQ(j["correlation"][2][2].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["correlation"][2][3].get<double>(), 0.0);
  EXPECT_EQ(ParseCalibrationJson(j.dump(), "cal.json").eocal_version, kVersion);
}

TEST(CalibrationJson, FailedWriteLeavesNoFile) {
  const std::string dir = eocal_test::TempDir() + "/missing_subdir";
  EXPECT_THROW(WriteCalibrationJson(dir + "/cal.json", SampleRecord()), Error);
  EXPECT_FALSE(eocal_test::FileExists(dir + "/cal.json"));
}

}  // namespace
}  // namespace eocal

namespace eocal {
namespace {

// The streamed JSON is byte for byte what nlohmann's dump(2) writes for the same document, for
// awkward numbers and ids too; the residuals CSV carries the same values.
// Formatted on several threads (many chunks), the streamed JSON and CSV are the same text as on
// one, and a sink that fails stops the stream with its error.
TEST(CalibrationJson, StreamsOnThreadsGiveTheSameTextAndStopOnASinkError) {
  CalibrationRecord r = SampleRecord();
  r.residuals.clear();
  r.residual_ids.clear();
  for (int k = 0; k < 25000; ++k) {
    ObservationResidual o{1e-4 * k, -2e-4 * k, 0.001 * (k % 17), k % 7 == 0};
    r.residual_ids.push_back("S" + std::to_string(k));
    if (k % 5 == 0) o.w = 0.1 * (k % 11), o.redundancy = 0.9, o.mdb_arcsec = 20, o.bnr = 0.1;
    r.residuals.push_back(o);
  }
  std::string one, three, csv_one, csv_three;
  StreamCalibrationJson(
      r, [&](std::string_view p) { one.append(p); }, true, 1);
  StreamCalibrationJson(
      r, [&](std::string_view p) { three.append(p); }, true, 3);
  EXPECT_EQ(one, three);
  EXPECT_EQ(one, FormatCalibrationJson(r));
  StreamResidualsCsv(
      r, [&](std::string_view p) { csv_one.append(p); }, 1);
  StreamResidualsCsv(
      r, [&](std::string_view p) { csv_three.append(p); }, 3);
  EXPECT_EQ(csv_one, csv_three);
  EXPECT_EQ(std::count(csv_three.begin(), csv_three.end(), '\n'), 25001);
  int calls = 0;
  EXPECT_THROW(StreamCalibrationJson(
                   r,
                   [&](std::string_view) {
                     if (++calls == 5) throw Error("disk full");
                   },
                   true, 3),
               Error);
  EXPECT_EQ(calls, 5);
}

TEST(CalibrationJson, StreamedResidualsAreByteIdenticalToTheDocument) {
  CalibrationRecord r = SampleRecord();
  const double values[] = {1e-5,   100000.0,    -0.0, 0.1, 1.0 / 3.0, 123456789012345678.0,
                           5e-324, std::nan("")};
  const char* ids[] = {"plain",       "with \"quotes\"", "tab\there", "back\\slash",
                       "caf\xc3\xa9", "ctl\x01",         "",          "S8"};
  r.residuals.clear();
  r.residual_ids.clear();
  for (int k = 0; k < 8; ++k) {
    ObservationResidual o{values[k], -values[(k + 3) % 8], values[(k + 5) % 8], k % 3 == 0};
    r.residual_ids.push_back(ids[k]);
    o.masked = k == 4;
    if (k % 2 == 0) {  // tested: the w-test and reliability fields, the range MDB on some
      o.w = 0.5 - k;
      o.redundancy = 0.25 * k;
      o.mdb_arcsec = values[(k + 2) % 8];
      if (k % 4 == 0) o.mdb_range = values[(k + 6) % 8];
      o.bnr = 1.0 / (k + 1);
      o.rejected = k == 6;
    }
    r.residuals.push_back(o);
  }
  std::vector<std::string> pieces;
  StreamCalibrationJson(r, [&](std::string_view p) { pieces.emplace_back(p); });
  EXPECT_GE(pieces.size(), 3u);  // head, residuals, tail
  std::string text;
  for (const std::string& p : pieces) text += p;
  EXPECT_EQ(text, FormatCalibrationJson(r));
  EXPECT_EQ(text, nlohmann::ordered_json::parse(text).dump(2) + "\n");
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
  ASSERT_EQ(j["residuals"].size(), 8u);
  EXPECT_EQ(j["residuals"][1]["id"], "with \"quotes\"");
  EXPECT_TRUE(j["residuals"][4]["masked"].get<bool>());
  EXPECT_FALSE(j["residuals"][3].contains("masked"));
  EXPECT_TRUE(j["residuals"][7]["az_deg"].is_null());
  EXPECT_TRUE(j["residuals"][0].contains("mdb_range"));
  EXPECT_FALSE(j["residuals"][2].contains("mdb_range"));
  EXPECT_TRUE(j["residuals"][6]["rejected"].get<bool>());
  EXPECT_FALSE(j["residuals"][1].contains("w"));
  // The CSV: a header and one line per residual, numbers as in the JSON.
  std::string csv;
  StreamResidualsCsv(r, [&](std::string_view p) { csv.append(p); });
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "id,az_deg,el_deg,range,outlier,masked");
  std::getline(in, line);
  EXPECT_EQ(line, "plain," + j["residuals"][0]["az_deg"].dump() + "," +
                      j["residuals"][0]["el_deg"].dump() + "," + j["residuals"][0]["range"].dump() +
                      ",true,false");
  int lines = 1;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 8);
}

}  // namespace
}  // namespace eocal
