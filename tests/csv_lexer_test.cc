#include "csv_lexer.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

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
  for (const char* s : {"0", "-0", "0.", ".5", "-.5", "5.", "000123.4500",
                        "0.000000000000000000001", "123456789012345", "1234567890123456",
                        "9007199254740993", "0.1234567890123456789", "1e5", "-2.5E-3", "+7.25"}) {
    double v = -1.0;
    ASSERT_TRUE(ParseDecimal(s, &v, nullptr)) << s;
    const std::string text = s[0] == '+' ? std::string(s + 1) : std::string(s);
    EXPECT_EQ(v, FromChars(text)) << s;
    EXPECT_EQ(std::signbit(v), std::signbit(FromChars(text))) << s;
  }
  for (const char* s : {".", "-", "1.2.3", "1-2", "12a", "--1", "+-1", "1 2", ""}) {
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

}  // namespace
}  // namespace internal
}  // namespace eocal
