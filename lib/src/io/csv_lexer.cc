#include "io/csv_lexer.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace eocal {
namespace internal {

std::string_view Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t')) --e;
  return s.substr(b, e - b);
}

namespace {

constexpr uint64_t kByteOnes = 0x0101010101010101ull, kByteHighs = 0x8080808080808080ull;

// The high bit of each byte of x that is zero is set, and of no byte below the lowest zero one
// (borrows run upwards only: above it a 0x01 byte may show too). Nonzero exactly when x has a
// zero byte; its lowest set bit is that of the first zero byte.
inline uint64_t ZeroBytes(uint64_t x) { return (x - kByteOnes) & ~x & kByteHighs; }

}  // namespace

std::string QuoteField(std::string_view s) {
  const bool plain = s.find_first_of(",\"#") == std::string_view::npos &&
                     (s.empty() || (s.front() != ' ' && s.back() != ' '));
  if (plain) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string QuoteTextCell(std::string_view s) {
  if (s.empty() || std::string_view("=+-@\t\r").find(s.front()) == std::string_view::npos)
    return QuoteField(s);
  std::string out = "\"'";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

size_t CountByte(std::string_view text, char c) {
  constexpr uint64_t kLow7 = 0x7f7f7f7f7f7f7f7full;
  const uint64_t pattern = kByteOnes * static_cast<unsigned char>(c);
  const char* const p = text.data();
  const size_t n = text.size();
  size_t count = 0, i = 0;
  while (i + 8 <= n) {
    // Up to 255 words: each byte of acc counts the matches of its lane without overflowing.
    uint64_t acc = 0;
    const size_t words = std::min<size_t>((n - i) / 8, 255);
    for (size_t k = 0; k < words; ++k, i += 8) {
      uint64_t w;
      std::memcpy(&w, p + i, 8);
      const uint64_t x = w ^ pattern;  // zero bytes where w has c
      // High bit of each byte set exactly when that byte of x is zero (no borrow across bytes,
      // unlike ZeroBytes(): a count needs every byte exact).
      acc += (~(((x & kLow7) + kLow7) | x) >> 7) & kByteOnes;
    }
    // The sum of acc's eight bytes (up to 8 x 255): pairs into 16-bit lanes, then those summed.
    constexpr uint64_t kEvenBytes = 0x00ff00ff00ff00ffull, kOnes16 = 0x0001000100010001ull;
    const uint64_t pairs = (acc & kEvenBytes) + ((acc >> 8) & kEvenBytes);
    count += (pairs * kOnes16) >> 48;
  }
  for (; i < n; ++i) count += p[i] == c;
  return count;
}

std::string Printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 40)) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", u);
      out += buf;
    }
  }
  if (s.size() > 40) out += "...";
  return out;
}

void CsvLexer::CheckBytes(std::string_view line, int line_no) const {
  for (size_t i = 0; i < line.size();) {
    // Eight ASCII bytes without a NUL at a time (the common case), then byte by byte.
    if (i + 8 <= line.size()) {
      uint64_t w;
      std::memcpy(&w, line.data() + i, 8);
      if (((w & kByteHighs) | ZeroBytes(w)) == 0) {
        i += 8;
        continue;
      }
    }
    const unsigned char c = static_cast<unsigned char>(line[i]);
    if (c < 0x80) {
      if (c == 0)
        Fail(line_no, static_cast<int>(i) + 1, "binary data (NUL byte): this is not a text file",
             "give the input as UTF-8 text");
      ++i;
      continue;
    }
    int len = (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    bool ok = len > 0 && i + len <= line.size();
    for (int k = 1; ok && k < len; ++k)
      ok = (static_cast<unsigned char>(line[i + k]) & 0xc0) == 0x80;
    if (!ok)
      Fail(line_no, static_cast<int>(i) + 1,
           "invalid UTF-8 byte sequence: this is not a UTF-8 text file",
           "save the file as UTF-8 text");
    i += len;
  }
}

namespace {

// The position of the first ',' of `line` at or after `from`, or line.size(): eight bytes at a
// time while eight are left (a zero byte of w ^ ",,,,,,,," marks a comma), then one by one.
inline size_t FindComma(std::string_view line, size_t from) {
  size_t i = from;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__ && defined(__GNUC__)
  for (; i + 8 <= line.size(); i += 8) {
    uint64_t w;
    std::memcpy(&w, line.data() + i, 8);
    const uint64_t commas = ZeroBytes(w ^ (kByteOnes * ','));
    if (commas != 0) return i + static_cast<size_t>(__builtin_ctzll(commas)) / 8;
  }
#endif
  while (i < line.size() && line[i] != ',') ++i;
  return i;
}

}  // namespace

void CsvLexer::Split(std::string_view line, int line_no, std::vector<Field>* fields) {
  fields->clear();
  unquoted_.clear();
  size_t i = 0;
  while (true) {
    Field f;
    size_t start = i;
    while (start < line.size() && (line[start] == ' ' || line[start] == '\t')) ++start;
    f.column = static_cast<int>(start) + 1;
    if (start < line.size() && line[start] == '"') {
      unquoted_.emplace_back();
      std::string& value = unquoted_.back();
      size_t j = start + 1;
      bool closed = false;
      while (j < line.size()) {
        if (line[j] == '"') {
          if (j + 1 < line.size() && line[j + 1] == '"') {
            value += '"';
            j += 2;
            continue;
          }
          closed = true;
          ++j;
          break;
        }
        value += line[j++];
      }
      if (!closed) Fail(line_no, f.column, "unterminated quoted field", "close the quote with \"");
      while (j < line.size() && (line[j] == ' ' || line[j] == '\t')) ++j;
      if (j < line.size() && line[j] != ',')
        Fail(line_no, static_cast<int>(j) + 1, "unexpected text after a quoted field",
             "separate fields with commas");
      f.text = value;
      f.quoted = true;
      fields->push_back(f);
      if (j >= line.size()) break;
      i = j + 1;
    } else {
      // Inline, not memchr: fields are short, and a call per field costs more.
      const size_t comma = FindComma(line, start);
      size_t e = comma;
      while (e > start && (line[e - 1] == ' ' || line[e - 1] == '\t')) --e;
      f.text = line.substr(start, e - start);
      fields->push_back(f);
      if (comma >= line.size()) break;
      i = comma + 1;
    }
  }
}

namespace {

// Exact powers of ten (every one up to 1e22 is a double).
constexpr double kPowersOfTen[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// Appends the decimal digits at *p (up to end) to m, advancing *p past them: eight at a time
// where eight are there (SWAR, little-endian), then one by one.
inline void AppendDigits(const char** p, const char* end, uint64_t* m) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  constexpr uint64_t kHigh = 0xf0f0f0f0f0f0f0f0ull, kZeros = 0x3030303030303030ull;
  while (end - *p >= 8) {
    uint64_t w;
    std::memcpy(&w, *p, 8);
    // Every byte '0'..'9': high nibble 3, and still 3 after adding 6.
    if (((w & kHigh) | (((w + 0x0606060606060606ull) & kHigh) >> 4)) != 0x3333333333333333ull)
      break;
    w -= kZeros;
    w = w * 10 + (w >> 8);  // each 16-bit lane: two digits' value (low byte)
    w = (((w & 0x000000ff000000ffull) * 0x000f424000000064ull) +
         (((w >> 16) & 0x000000ff000000ffull) * 0x0000271000000001ull)) >>
        32;  // the eight digits' value
    *m = *m * 100000000 + w;
    *p += 8;
  }
#endif
  while (*p < end && static_cast<unsigned char>(**p - '0') < 10) *m = *m * 10 + (*(*p)++ - '0');
}

// The common form [-]digits[.digits] whose digits, read as one integer m, are below 2^53: m is
// then exact, and so is 10^k for the k <= 22 digits after the point, and the value m / 10^k is
// one correctly rounded division (Clinger's fast path): the same double std::from_chars gives.
// False (nothing written) for any other form, which std::from_chars then decides.
bool ParsePlainDecimal(std::string_view s, double* v) {
  const char* p = s.data();
  const char* const end = p + s.size();
  const bool negative = p < end && *p == '-';
  p += negative;
  uint64_t m = 0;
  const char* const int_start = p;
  AppendDigits(&p, end, &m);
  const ptrdiff_t int_digits = p - int_start;
  ptrdiff_t fraction = 0;
  if (p < end && *p == '.') {
    const char* const frac_start = ++p;
    AppendDigits(&p, end, &m);
    fraction = p - frac_start;
  }
  // At most 19 digits cannot overflow m (more may have wrapped it: rejected here); an exponent or
  // other text is left to from_chars.
  if (p != end || int_digits + fraction == 0 || int_digits + fraction > 19 || fraction > 22 ||
      m >= (uint64_t{1} << 53))
    return false;
  const double x = static_cast<double>(m) / kPowersOfTen[fraction];
  *v = negative ? -x : x;
  return true;
}

}  // namespace

bool ParseDecimal(std::string_view s, double* v, bool* finite) {
  if (finite) *finite = false;
  if (!s.empty() && s[0] == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s[0] == '-') return false;  // "+-5"
  }
  // After the sign: a digit or a '.' (from_chars would read "-5" after a '+'); NaN and infinity
  // (any case) are numbers that are not finite.
  const size_t first = !s.empty() && s[0] == '-' ? 1 : 0;
  if (s.size() <= first ||
      !(std::isdigit(static_cast<unsigned char>(s[first])) || s[first] == '.')) {
    std::string word(s.substr(first));  // off the hot path: not a digit
    std::transform(word.begin(), word.end(), word.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (word != "nan" && word != "inf" && word != "infinity") return false;
    *v = word == "nan" ? std::nan("") : HUGE_VAL;
    return true;
  }
  if (ParsePlainDecimal(s, v)) {
    if (finite) *finite = true;
    return true;
  }
  const auto res = std::from_chars(s.data(), s.data() + s.size(), *v);
  if (res.ptr != s.data() + s.size()) return false;
  if (res.ec == std::errc::invalid_argument) return false;
  const bool ok = res.ec == std::errc() && std::isfinite(*v);
  if (finite) *finite = ok;
  return ok || res.ec == std::errc::result_out_of_range;
}

double CsvLexer::Number(const Field& f, int line_no, const char* column_name) const {
  double v = 0.0;
  bool finite = false;
  const bool number = ParseDecimal(f.text, &v, &finite);
  if (!number) {
    Fail(line_no, f.column,
         std::string("column '") + column_name + "': '" + Printable(f.text) + "' is not a number",
         "use a plain decimal number with '.' as the decimal point, e.g. 12.5");
  }
  if (!finite) {
    Fail(line_no, f.column,
         std::string("column '") + column_name + "': '" + Printable(f.text) +
             "' is not a finite number",
         "NaN and infinity are not valid readings; leave an optional cell empty instead");
  }
  return v;
}

}  // namespace internal
}  // namespace eocal
