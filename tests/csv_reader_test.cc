#include "eocal/csv_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "eocal/read_observations.h"
#include "test_support.h"

namespace eocal {
namespace {

using ::testing::HasSubstr;

const char kHeader[] = "id,gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,ref_range_m\n";

ObservationSet Parse(const std::string& text, const CsvReadOptions& options = CsvReadOptions()) {
  return ParseObservationsCsv(text, "obs.csv", options);
}

// Expects a parse failure at `line`:`column` whose message contains `fragment`.
void ExpectError(const std::string& text, int line, int column, const std::string& fragment,
                 const CsvReadOptions& options = CsvReadOptions()) {
  try {
    Parse(text, options);
    FAIL() << "no error for:\n" << text;
  } catch (const Error& e) {
    EXPECT_EQ(e.where().file, "obs.csv");
    EXPECT_EQ(e.where().line, line) << e.what();
    EXPECT_EQ(e.where().column, column) << e.what();
    EXPECT_THAT(std::string(e.what()), HasSubstr(fragment));
    EXPECT_THAT(std::string(e.what()),
                HasSubstr("obs.csv:" + std::to_string(line) + ":" + std::to_string(column)));
  }
}

TEST(CsvReader, ReadsThePaperExample) {
  CsvReadOptions options;
  options.convention = AzimuthConvention::kXCounterClockwise;
  CsvReadSummary summary;
  const ObservationSet set =
      ReadObservationsCsv(eocal_test::DataPath("paper_example.csv"), options, &summary);
  ASSERT_EQ(set.size(), 3);
  EXPECT_EQ(set.id(0), "P1");
  EXPECT_DOUBLE_EQ(set.observations[0].gimbal_az_deg, 128.777538413813);
  EXPECT_DOUBLE_EQ(set.observations[2].gimbal_range, 1.352349668902);
  EXPECT_NEAR(set.observations[1].target_in_local.norm(), 1.0, 1e-15);
  EXPECT_FALSE(set.observations[1].reference_is_direction);
  EXPECT_TRUE(set.AllHaveGimbalRange());
  EXPECT_EQ(set.observations[0].source_line, 8);  // 6 comment lines, the header on line 7
}

// One rule for weights in every reader: any positive finite weight, or 0 to mask (issue 26, 8).
TEST(CsvReader, AnyPositiveFiniteWeight) {
  const std::string head = "gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,weight\n";
  const ObservationSet set = Parse(head + "1,2,1,2,1e300\n3,4,3,4,1e-300\n5,6,5,6,0\n");
  EXPECT_EQ(set.observations[0].weight, 1e300);
  EXPECT_EQ(set.observations[1].weight, 1e-300);
  EXPECT_TRUE(set.observations[2].masked());
  for (const char* bad : {"-1", "inf", "nan", "1e400"})
    EXPECT_THROW(Parse(head + "1,2,1,2," + std::string(bad) + "\n"), Error) << bad;
}

TEST(CsvReader, ColumnsInAnyOrderWithCommentsBlankLinesCrlfAndBom) {
  const std::string text =
      "\xEF\xBB\xBF# comment\r\n\r\nref_el_deg, ref_az_deg ,gimbal_el_deg,gimbal_az_deg,weight\r\n"
      "10,20,11,21,2\r\n  # another\n5,100,6,101,\n30,200,31,201,0.5\n";
  const ObservationSet set = Parse(text);
  ASSERT_EQ(set.size(), 3);
  EXPECT_DOUBLE_EQ(set.observations[0].gimbal_az_deg, 21.0);
  EXPECT_DOUBLE_EQ(set.observations[0].gimbal_el_deg, 11.0);
  EXPECT_DOUBLE_EQ(set.observations[0].weight, 2.0);
  EXPECT_DOUBLE_EQ(set.observations[1].weight, 1.0);  // empty cell: default
  EXPECT_TRUE(set.observations[0].reference_is_direction);
  EXPECT_FALSE(set.observations[0].has_gimbal_range());
  const Eigen::Vector3d u = UnitVectorFromAzEl(20, 10, AzimuthConvention::kNorthClockwise);
  EXPECT_LT((set.observations[0].target_in_local - u).norm(), 1e-15);
}

TEST(CsvReader, QuotedIdsAndUnknownColumnsWarn) {
  CsvReadSummary summary;
  const ObservationSet set = ParseObservationsCsv(
      "id,gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,note\n\"A, 1\",1,2,3,4,x\n"
      "\"B \"\"x\"\"\",5,6,7,8,y\n",
      "obs.csv", CsvReadOptions(), &summary);
  ASSERT_EQ(set.size(), 2);
  EXPECT_EQ(set.id(0), "A, 1");
  EXPECT_EQ(set.id(1), "B \"x\"");
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_THAT(summary.warnings[0], HasSubstr("unknown column 'note'"));
}

TEST(CsvReader, ErrorsNameLineAndColumn) {
  const std::string h = kHeader;
  ExpectError(h + "P1,10,abc,12,13,100\n", 2, 7, "'abc' is not a number");
  ExpectError(h + "P1,10,5,12,13,100\nP2,10,5,12,13\n", 3, 14, "expected 6 fields");
  ExpectError(h + "P1,10,5,12,13,100,7\n", 2, 19, "expected 6 fields");
  ExpectError(h + "P1,10,nan,12,13,100\n", 2, 7, "not a finite number");
  ExpectError(h + "P1,10,5,inf,13,100\n", 2, 9, "not a finite number");
  ExpectError(h + "P1,10,95,12,13,100\n", 2, 7, "outside [-90, 90]");
  ExpectError(h + "P1,400,5,12,13,100\n", 2, 4, "outside [-360, 360]");
  ExpectError(h + "P1,10,5,12,13,-4\n", 2, 15, "must be > 0");
  ExpectError(h + "P1,10,5,12,13,100\nP1,11,6,12,13,100\n", 3, 1,
              "duplicated id 'P1' (first on line 2)");
  ExpectError(h + "P1,10,,12,13,100\n", 2, 7, "'gimbal_el_deg' is empty");
  ExpectError(h + "P1,10 5,5,12,13,100\n", 2, 4, "is not a number");
}

TEST(CsvReader, HeaderErrors) {
  ExpectError("id,gimbal_az_deg,ref_az_deg,ref_el_deg\n1,2,3,4\n", 1, 1,
              "missing required column 'gimbal_el_deg'");
  ExpectError("gimbal_az_deg,gimbal_el_deg,gimbal_az_deg,ref_az_deg,ref_el_deg\n", 1, 29,
              "duplicated column 'gimbal_az_deg'");
  ExpectError("gimbal_az_deg,gimbal_el_deg\n1,2\n", 1, 1, "no reference columns");
  ExpectError("gimbal_az_deg,gimbal_el_deg,ref_az_deg\n1,2,3\n", 1, 1,
              "missing required column 'ref_el_deg'");
  ExpectError("gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg,ref_lat_deg\n", 1, 1,
              "both local");
  ExpectError("gimbal_az_deg,gimbal_el_deg,ref_lat_deg,ref_lon_deg,ref_h_m\n1,2,3,4,5\n", 1, 29,
              "need the station");
  ExpectError("gimbal_az_deg,gimbal_el_deg,ref_lat_deg,ref_lon_deg,ref_h_m\n1,2,3,4,5\n", 1, 29,
              "--station=LAT,LON,H");
  // Another separator than the comma, and line ends of CR alone (with and without a comment
  // first): said as such, not as a missing column or an empty file.
  ExpectError("gimbal_az_deg;gimbal_el_deg;ref_az_deg;ref_el_deg\n1;2;3;4\n", 1, 14,
              "one column with semicolons");
  ExpectError("gimbal_az_deg\tgimbal_el_deg\tref_az_deg\tref_el_deg\n1\t2\t3\t4\n", 1, 14,
              "one column with tabs");
  ExpectError("gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\r1,2,3,4\r", 1, 50,
              "lines end in CR alone");
  ExpectError("# a comment\rgimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\r1,2,3,4\r", 1, 12,
              "lines end in CR alone");
  // A TPOINT file read as CSV: the header's error says what the file looks like.
  try {
    ReadObservationsOptions as_csv;
    as_csv.format = ObservationFormat::kCsv;
    ReadObservations(eocal_test::DataPath("mmt/k_and_e.dat"), as_csv);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.hint(), HasSubstr("--format=tpoint"));
  }
  // --exclude on a file without ids says so.
  ObservationSet no_ids = Parse("gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\n1,2,3,4\n");
  try {
    MaskObservationsById({"S1"}, &no_ids);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("has no ids"));
  }
  // CRLF stays fine.
  EXPECT_EQ(Parse("gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\r\n1,2,3,4\r\n").size(), 1);
}

TEST(CsvReader, EmptyAndBinaryAndOverlongInput) {
  ExpectError("", 1, 1, "empty file");
  ExpectError("# only a comment\n\n", 2, 1, "empty file");
  ExpectError(kHeader, 1, 1, "no observations");
  ExpectError(std::string("id,gimbal_az_deg\x00,x\n", 20), 1, 17, "binary data");
  ExpectError("id,gimbal_az_deg,\xff\xfe\n", 1, 18, "invalid UTF-8");
  CsvReadOptions small;
  small.max_line_bytes = 100;
  ExpectError(std::string(kHeader) + std::string(200, '1') + "\n", 2, 101, "longer than 100 bytes",
              small);
  ExpectError("id,gimbal_az_deg,gimbal_el_deg,ref_az_deg,ref_el_deg\n\"P1,1,2,3,4\n", 2, 1,
              "unterminated quoted field");
}

TEST(CsvReader, MissingFileIsAClearError) {
  try {
    ReadObservationsCsv("/nonexistent/obs.csv", CsvReadOptions());
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("/nonexistent/obs.csv: cannot open"));
  }
}

std::string LargeCsv(int lines) {
  std::string text =
      "# a large "
      "file\nid,gimbal_az_deg,gimbal_el_deg,gimbal_range_m,ref_az_deg,ref_el_deg,ref_range_m\n";
  char buf[160];
  for (int i = 0; i < lines; ++i) {
    std::snprintf(buf, sizeof(buf), "T%d,%.6f,%.6f,%.3f,%.6f,%.6f,%.3f\n", i,
                  std::fmod(i * 0.37, 360.0), std::fmod(i * 0.011, 80.0), 100.0 + i % 1000,
                  std::fmod(i * 0.37 + 0.01, 360.0), std::fmod(i * 0.011, 80.0), 100.0 + i % 1000);
    text += buf;
    if (i % 50000 == 7) text += "# a comment inside\n";
  }
  return text;
}

TEST(CsvReader, TwoThreadsGiveTheSameSetAsOne) {
  const std::string text = LargeCsv(120000);  // > 4 MiB
  ASSERT_GT(text.size(), size_t{1} << 22);
  CsvReadOptions one, two;
  two.num_threads = 2;
  CsvReadSummary s1, s2;
  const ObservationSet a = ParseObservationsCsv(text, "big.csv", one, &s1);
  const ObservationSet b = ParseObservationsCsv(text, "big.csv", two, &s2);
  ASSERT_EQ(a.size(), 120000);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(s1.num_lines, s2.num_lines);
  for (int i = 0; i < a.size(); i += 997) {
    EXPECT_EQ(a.id(i), b.id(i));
    EXPECT_EQ(a.observations[i].source_line, b.observations[i].source_line);
    EXPECT_EQ(a.observations[i].gimbal_az_deg, b.observations[i].gimbal_az_deg);
    EXPECT_EQ(a.observations[i].target_in_local, b.observations[i].target_in_local);
  }
  EXPECT_EQ(a.observations.back().source_line, b.observations.back().source_line);
}

// Ids longer than the room the reader reserves per line (their lists grow while parsing), in a
// file read in parallel parts: every id as written, in order.
TEST(CsvReader, LongIdsInAParallelReadAreKeptInOrder) {
  std::string text = LargeCsv(60000);
  std::vector<std::string> ids;
  std::string out;
  size_t pos = 0;
  for (size_t nl; (nl = text.find('\n', pos)) != std::string::npos; pos = nl + 1) {
    std::string line = text.substr(pos, nl - pos);
    if (line[0] == 'T') {
      const std::string id =
          line.substr(0, line.find(',')) + std::string(40 + ids.size() % 50, 'x');
      ids.push_back(id);
      line = id + line.substr(line.find(','));
    }
    out += line + "\n";
  }
  ASSERT_GT(out.size(), size_t{1} << 22);
  CsvReadOptions two;
  two.num_threads = 2;
  const ObservationSet set = ParseObservationsCsv(out, "long.csv", two);
  ASSERT_EQ(set.size(), static_cast<int>(ids.size()));
  for (int i = 0; i < set.size(); ++i) ASSERT_EQ(set.id(i), ids[i]) << i;
}

TEST(CsvReader, TwoThreadsReportTheFirstErrorInTheFile) {
  std::string text = LargeCsv(120000);
  // A bad number near the end (second half) and, in a copy, one near the start too.
  const size_t late = text.rfind("\nT119990,");
  std::string late_bad = text;
  late_bad.replace(late_bad.find(',', late + 1) + 1, 1, "x");
  CsvReadOptions two;
  two.num_threads = 2;
  int late_line = 0;
  try {
    ParseObservationsCsv(late_bad, "big.csv", two);
    FAIL();
  } catch (const Error& e) {
    late_line = e.where().line;
    EXPECT_THAT(std::string(e.what()), HasSubstr("is not a number"));
  }
  try {
    ParseObservationsCsv(late_bad, "big.csv", CsvReadOptions());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.where().line, late_line);  // the same line as the one-thread parse
  }
  std::string both_bad = late_bad;
  const size_t early = both_bad.find("\nT5,");
  both_bad.replace(both_bad.find(',', early + 1) + 1, 1, "y");
  try {
    ParseObservationsCsv(both_bad, "big.csv", two);
    FAIL();
  } catch (const Error& e) {
    EXPECT_LT(e.where().line, 20);
    EXPECT_THAT(std::string(e.what()), HasSubstr("'y"));
  }
}

// Duplicates across the parts of a parallel read: the first repeat by line is reported, with the
// line of its first occurrence, the same as on one thread.
TEST(CsvReader, RepeatedIdsInALargeFileReportTheFirstRepeat) {
  std::string text = LargeCsv(120000);
  auto rename = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find("\n" + from + ",");
    ASSERT_NE(at, std::string::npos);
    text.replace(at + 1, from.size(), to);
  };
  rename("T100000", "T50");    // repeats T50 (line ~52), far later
  rename("T60000", "T70000");  // T70000's own line is then the first repeat
  auto line_of = [&](const std::string& id_line_start, size_t from = 0) {
    const size_t at = text.find("\n" + id_line_start + ",", from);
    return 2 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  };
  const int renamed_line = line_of("T70000");
  const int original_line = line_of("T70000", text.find("\nT70000,") + 1);
  ASSERT_LT(renamed_line, original_line);
  for (int threads : {1, 2}) {
    CsvReadOptions options;
    options.num_threads = threads;
    try {
      ParseObservationsCsv(text, "big.csv", options);
      FAIL() << threads;
    } catch (const Error& e) {
      EXPECT_EQ(e.where().line, original_line) << threads;
      EXPECT_EQ(e.where().column, 1);
      EXPECT_THAT(std::string(e.what()), HasSubstr("duplicated id 'T70000' (first on line " +
                                                   std::to_string(renamed_line) + ")"));
    }
  }
}

TEST(CsvReader, GeodeticReferencesWithStation) {
  CsvReadOptions options;
  options.station = GeodeticPosition{34.0, 108.0, 400.0};
  const ObservationSet set = Parse(
      "id,gimbal_az_deg,gimbal_el_deg,ref_lat_deg,ref_lon_deg,ref_h_m\n"
      "N,0,0,34.01,108.0,400\nE,90,0,34.0,108.01,400\nU,0,80,34.0,108.0,1400\n",
      options);
  ASSERT_EQ(set.size(), 3);
  // About 1109 m north, 923 m east, 1000 m up.
  EXPECT_NEAR(set.observations[0].target_in_local.y(), 1109.0, 2.0);
  EXPECT_NEAR(set.observations[0].target_in_local.x(), 0.0, 1e-6);
  EXPECT_NEAR(set.observations[1].target_in_local.x(), 923.0, 2.0);
  EXPECT_NEAR(set.observations[2].target_in_local.z(), 1000.0, 1e-6);
  EXPECT_FALSE(set.observations[0].reference_is_direction);
}

}  // namespace
}  // namespace eocal
