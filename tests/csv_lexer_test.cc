#include "io/csv_lexer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace eocal {
namespace internal {
namespace {

double FromChars(const std::string& s) {
  double v = 0.0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

// ParseDecimal's fast path for plain decimals must give exactly std::from_chars' double.
TEST(CsvLexer, PlainDecimalsParseToTheSameDoubleAsFromChars) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-12, 12), precision(0, 17);
  char buf[64];
  for (int trial = 0; trial < 200000; ++trial) {
    const double x = mantissa(rng) * std::pow(10.0, exponent(rng));
    std::snprintf(buf, sizeof(buf), "%.*f", precision(rng), x);
    const std::string s = buf;
    double v = -1.0;
    bool finite = false;
    ASSERT_TRUE(ParseDecimal(s, &v, &finite)) << s;
    EXPECT_TRUE(finite);
    const double expected = FromChars(s);
    ASSERT_EQ(std::signbit(v), std::signbit(expected)) << s;
    ASSERT_EQ(v, expected) << s;
  }
  for (const char* s : {"0",
                        "-0",
                        "0.",
                        ".5",
                        "-.5",
                        "5.",
                        "000123.4500",
                        "0.000000000000000000001",
                        "123456789012345",
                        "1234567890123456",
                        "9007199254740993",
                        "0.1234567890123456789",
                        "1e5",
                        "-2.5E-3",
                        "+7.25",
                        "12345678",
                        "-87654321.12345678",
                        "0.99999999",
                        "1234567.123456789e2",
                        "12345678901234567890123",
                        "0.00000000000000000000012345678"}) {
    double v = -1.0;
    ASSERT_TRUE(ParseDecimal(s, &v, nullptr)) << s;
    const std::string text = s[0] == '+' ? std::string(s + 1) : std::string(s);
    EXPECT_EQ(v, FromChars(text)) << s;
    EXPECT_EQ(std::signbit(v), std::signbit(FromChars(text))) << s;
  }
  for (const char* s : {".", "-", "1.2.3", "1-2", "12a", "--1", "+-1", "1 2", "", "1234567:9",
                        "12345678/", "1234567a.5", "0.1234567 ", "12345678.1234567x"}) {
    double v = 0.0;
    EXPECT_FALSE(ParseDecimal(s, &v, nullptr)) << s;
  }
}

TEST(CsvLexer, ChecksEveryByteOfLongLines) {
  CsvLexer lexer("x.csv");
  std::string line(40, 'a');
  lexer.CheckBytes(line, 1);  // ASCII passes
  for (size_t at : {0, 7, 8, 15, 33, 39}) {
    std::string bad = line;
    bad[at] = '\0';
    try {
      lexer.CheckBytes(bad, 3);
      FAIL() << at;
    } catch (const Error& e) {
      EXPECT_EQ(e.where().column, static_cast<int>(at) + 1);
    }
    bad[at] = static_cast<char>(0xff);
    try {
      lexer.CheckBytes(bad, 3);
      FAIL() << at;
    } catch (const Error& e) {
      EXPECT_EQ(e.where().column, static_cast<int>(at) + 1);
    }
    bad = line;
    bad.replace(at, 1, "\xc3\xa9");  // UTF-8 e-acute is text
    lexer.CheckBytes(bad, 3);
  }
}

// Fields of every length around the eight-byte steps of the comma search, with spaces around
// them and empty ones: each field's text and 1-based column as written.
TEST(CsvLexer, SplitFindsEveryFieldAndItsColumn) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string line;
    std::vector<std::string> texts;
    std::vector<int> columns;
    const int n = 1 + static_cast<int>(rng() % 9);
    for (int k = 0; k < n; ++k) {
      if (k > 0) line += ',';
      line += std::string(rng() % 3, ' ');
      columns.push_back(static_cast<int>(line.size()) + 1);
      std::string text;
      for (int c = static_cast<int>(rng() % 20); c > 0; --c) text += "0123456789.-eAz"[rng() % 15];
      texts.push_back(text);
      line += text + std::string(rng() % 3, rng() % 2 ? ' ' : '\t');
    }
    CsvLexer lexer("x.csv");
    std::vector<Field> fields;
    lexer.Split(line, 1, &fields);
    ASSERT_EQ(fields.size(), texts.size()) << line;
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(fields[k].text, texts[k]) << line;
      if (!texts[k].empty()) {
        EXPECT_EQ(fields[k].column, columns[k]) << line;
      }
    }
  }
}

// Against a byte-by-byte count: every offset and length around the eight-byte words, dense runs
// (a lane that matches in every word of a 255-word block) and sparse random bytes.
TEST(CsvLexer, CountByteCountsEveryMatch) {
  std::mt19937 rng(7);
  std::string random(20000, ' ');
  for (char& c : random) c = static_cast<char>(rng() % 256);
  const std::string dense(5000, '\n');
  const std::string mixed = dense + random + std::string(4097, 'x') + dense;
  for (const std::string* text : std::vector<const std::string*>{&random, &dense, &mixed}) {
    for (size_t offset : {0, 1, 3, 7, 8, 9}) {
      for (size_t length : {size_t{0}, size_t{1}, size_t{7}, size_t{8}, size_t{15}, size_t{2040},
                            size_t{2041}, text->size() - offset}) {
        if (offset + length > text->size()) continue;
        const std::string_view view = std::string_view(*text).substr(offset, length);
        for (char c : {'\n', 'x', '\0', static_cast<char>(0xff), static_cast<char>(0x80)}) {
          EXPECT_EQ(CountByte(view, c),
                    static_cast<size_t>(std::count(view.begin(), view.end(), c)))
              << "offset " << offset << " length " << length << " byte " << int(c);
        }
      }
    }
  }
}

}  // namespace
}  // namespace internal
}  // namespace eocal
