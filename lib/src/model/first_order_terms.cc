#include "eocal/first_order_terms.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "eocal/angles.h"
#include "eocal/parameters.h"

namespace eocal {
namespace {

constexpr char kResults[] = "AESZ";
constexpr char kCoordinates[] = "AEZ";
constexpr int kComponentCodes = 2 * 3 * 9;  // function x coordinate x frequency

int IndexIn(const char* set, char c) {
  const char* p = std::strchr(set, c);
  return c != '\0' && p != nullptr ? static_cast<int>(p - set) : -1;
}

// 1..54 for a component, 0 for none.
int ComponentCode(const HarmonicComponent& c) {
  return 1 + (c.function == 'C' ? 27 : 0) + 9 * IndexIn(kCoordinates, c.coordinate) +
         (c.frequency - 1);
}

HarmonicComponent ComponentOfCode(int code) {
  --code;
  HarmonicComponent c;
  c.function = code >= 27 ? 'C' : 'S';
  c.coordinate = kCoordinates[(code % 27) / 9];
  c.frequency = code % 9 + 1;
  return c;
}

double Argument(char coordinate, double az_tpoint, double el) {
  return coordinate == 'A' ? az_tpoint : coordinate == 'E' ? el : M_PI / 2 - el;
}

// The product of a harmonic's components at TPOINT's azimuth A' and the elevation.
double HarmonicValue(const HarmonicTerm& h, double az_tpoint, double el) {
  double f = 1.0;
  for (const HarmonicComponent& c : h.components) {
    const double x = c.frequency * Argument(c.coordinate, az_tpoint, el);
    f *= c.function == 'S' ? std::sin(x) : std::cos(x);
  }
  return f;
}

}  // namespace

bool ParseHarmonic(const std::string& name, HarmonicTerm* h, std::string* error) {
  auto fail = [&](size_t at, const std::string& what) {
    *error = "'" + name + "' is not a harmonic term: " + what + " at character " +
             std::to_string(at + 1) +
             " (grammar: H, the result A E S or Z, then 1 to 3 components S or C of A, E or Z "
             "with a frequency 1-9, e.g. HASA2, HECE3, HZCZ2SA)";
    return false;
  };
  if (name.size() < 4 || name[0] != 'H') return fail(0, "it does not start with H + result");
  if (IndexIn(kResults, name[1]) < 0) return fail(1, "the result must be A, E, S or Z");
  h->result = name[1];
  h->components.clear();
  size_t i = 2;
  while (i < name.size()) {
    HarmonicComponent c;
    if (name[i] != 'S' && name[i] != 'C') return fail(i, "expected S or C");
    c.function = name[i++];
    if (i >= name.size() || IndexIn(kCoordinates, name[i]) < 0)
      return fail(i, "expected the coordinate A, E or Z");
    c.coordinate = name[i++];
    if (i < name.size() && name[i] >= '0' && name[i] <= '9') {
      c.frequency = name[i] - '0';
      if (c.frequency == 0) return fail(i, "the frequency must be 1-9");
      ++i;
      if (i < name.size() && name[i] >= '0' && name[i] <= '9')
        return fail(i, "the frequency must be a single digit 1-9");
    }
    if (static_cast<int>(h->components.size()) == kMaxHarmonicComponents)
      return fail(i, "more than 3 components");
    h->components.push_back(c);
  }
  return true;
}

std::string HarmonicName(const HarmonicTerm& h) {
  std::string out = std::string("H") + h.result;
  for (const HarmonicComponent& c : h.components) {
    out += c.function;
    out += c.coordinate;
    if (c.frequency != 1) out += static_cast<char>('0' + c.frequency);
  }
  return out;
}

int HarmonicTermId(const HarmonicTerm& h) {
  int code = 0;
  for (int k = static_cast<int>(h.components.size()) - 1; k >= 0; --k)
    code = code * (kComponentCodes + 1) + ComponentCode(h.components[k]);
  return kFirstHarmonicTerm + IndexIn(kResults, h.result) + 4 * code;
}

bool HarmonicOfTerm(int term, HarmonicTerm* h) {
  if (term < kFirstHarmonicTerm) return false;
  int code = term - kFirstHarmonicTerm;
  h->result = kResults[code % 4];
  code /= 4;
  h->components.clear();
  while (code > 0) {
    const int c = code % (kComponentCodes + 1);
    if (c == 0 || static_cast<int>(h->components.size()) == kMaxHarmonicComponents) return false;
    h->components.push_back(ComponentOfCode(c));
    code /= kComponentCodes + 1;
  }
  return !h->components.empty();
}

void FirstOrderBasis(int term, const TermArguments& at, double* d_az, double* d_el) {
  *d_az = 0.0, *d_el = 0.0;
  // TPOINT's harmonic azimuth A' = 180 deg - A (north_cw); dA' = -dA.
  const double obs_az = M_PI - at.observed_az, enc_az = M_PI - at.encoder_az;
  const double e = at.observed_el;
  switch (term) {
    case kTermACEC:
      *d_az = -std::cos(enc_az);
      return;
    case kTermACES:
      *d_az = -std::sin(enc_az);
      return;
    case kTermECEC:
      *d_el = std::cos(at.encoder_el);
      return;
    case kTermECES:
      *d_el = std::sin(at.encoder_el);
      return;
    case kTermNRX:
      *d_az = -1.0, *d_el = -std::sin(e);
      return;
    case kTermNRY:
      *d_az = -std::tan(e), *d_el = std::cos(e);
      return;
    default:
      break;
  }
  HarmonicTerm h;
  if (!HarmonicOfTerm(term, &h)) return;
  const double f = HarmonicValue(h, obs_az, e);
  switch (h.result) {
    case 'A':
      *d_az = -f;
      return;
    case 'S':
      *d_az = -f / std::max(std::abs(std::cos(e)), 1e-3);
      return;
    case 'E':
      *d_el = f;
      return;
    default:
      *d_el = -f;
      return;  // 'Z'
  }
}

double FirstOrderSouthZeroSign(int term) {
  switch (term) {
    case kTermACES:
      return -1.0;
    case kTermACEC:
    case kTermECEC:
    case kTermECES:
      return 1.0;
    case kTermNRX:
    case kTermNRY:
      return 0.0;
    default:
      break;
  }
  HarmonicTerm h;
  if (!HarmonicOfTerm(term, &h)) return 1.0;
  double sign = h.result == 'A' || h.result == 'S' ? -1.0 : 1.0;
  for (const HarmonicComponent& c : h.components) {
    if (c.coordinate != 'A') continue;
    const bool odd = c.frequency % 2 == 1;
    // sin(k (180 - x)) = -(-1)^k sin(kx), cos(k (180 - x)) = (-1)^k cos(kx).
    sign *= c.function == 'S' ? (odd ? 1.0 : -1.0) : (odd ? -1.0 : 1.0);
  }
  return sign;
}

bool FirstOrderTerms::Any() const {
  return std::any_of(arcsec.begin(), arcsec.end(), [](double v) { return v != 0.0; });
}

bool FirstOrderTerms::Has(int term) const {
  return std::find(ids.begin(), ids.end(), term) != ids.end();
}

double FirstOrderTerms::Value(int term) const {
  const auto it = std::find(ids.begin(), ids.end(), term);
  return it == ids.end() ? 0.0 : arcsec[it - ids.begin()];
}

void FirstOrderTerms::Set(int term, double value) {
  const auto it = std::find(ids.begin(), ids.end(), term);
  if (it != ids.end()) {
    arcsec[it - ids.begin()] = value;
    return;
  }
  ids.push_back(term);
  arcsec.push_back(value);
}

void FirstOrderTerms::Correction(const TermArguments& at, double* d_az, double* d_el) const {
  *d_az = 0.0, *d_el = 0.0;
  for (size_t k = 0; k < ids.size(); ++k) {
    if (arcsec[k] == 0.0) continue;
    double a, e;
    FirstOrderBasis(ids[k], at, &a, &e);
    *d_az += a * arcsec[k] / kArcsecPerRad;
    *d_el += e * arcsec[k] / kArcsecPerRad;
  }
}

}  // namespace eocal
