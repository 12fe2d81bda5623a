// TPOINT's first-order terms: corrections dA, dE added to the encoder reading before the rigorous
// model (the rotation, the pitch offset and CA, NPAE, TF, TX; axis_terms.h), each linear in its
// coefficient (arcsec). Signs and arguments are TPOINT's, established from its published fits of
// the runs in ../shared/realdata (docs/terms.md):
//
//   harmonics  H + result + components, e.g. HASA2, HECE3, HSSE5, HZCZ2SA. result A (azimuth),
//              E (elevation), S (left-right on the sky: the azimuth correction times cos E), Z
//              (zenith distance: minus the elevation correction); each component S or C (sine,
//              cosine) of A, E or Z (= 90 deg - E) with a frequency 1-9 (1 not written). The
//              arguments are the observed (true) position, the azimuth in TPOINT's harmonic
//              convention A' = 180 deg - A (A north_cw). With f the product of the components:
//                A: dA = -c f      S: dA = -c f / cos E      E: dE = +c f      Z: dE = -c f
//   ACEC ACES  azimuth encoder centring:   dA = -c cos A', -c sin A' at the encoder azimuth
//   ECEC ECES  elevation encoder centring: dE = +c cos E,  +c sin E  at the encoder elevation
//   NRX        Nasmyth rotator displacement, horizontal: dA = -c,       dE = -c sin E
//   NRY        Nasmyth rotator displacement, vertical:   dA = -c tan E, dE = +c cos E
//
// where dA = A_true - A_encoder (north_cw) and dE = E_true - E_encoder. The encoder-centring
// terms follow the harmonics' convention (no published fit in ../shared/realdata uses them);
// NRX and NRY are those of a right Nasmyth focus (TPOINT's ROTNR; the published 2020-02-19 fit).
#ifndef EOCAL_FIRST_ORDER_TERMS_H_
#define EOCAL_FIRST_ORDER_TERMS_H_

#include <string>
#include <vector>

namespace eocal {

struct HarmonicComponent {
  char function = 'S';    // 'S' sine, 'C' cosine
  char coordinate = 'A';  // 'A' azimuth, 'E' elevation, 'Z' zenith distance
  int frequency = 1;      // 1-9
};

struct HarmonicTerm {
  char result = 'A';  // 'A', 'E', 'S', 'Z'
  std::vector<HarmonicComponent> components;
};

// The most components a harmonic may have.
constexpr int kMaxHarmonicComponents = 3;

// Parses TPOINT's harmonic grammar (upper case: "HASA2", "HESE", "HZCZ2SA"). Returns false and
// sets *error (what is wrong, at which character) when `name` starts with H but is not one.
bool ParseHarmonic(const std::string& name, HarmonicTerm* harmonic, std::string* error);
// The canonical spelling: frequency 1 not written ("HESE", "HASA2").
std::string HarmonicName(const HarmonicTerm& harmonic);
// The term id of a harmonic (>= kFirstHarmonicTerm, parameters.h), and back.
int HarmonicTermId(const HarmonicTerm& harmonic);
bool HarmonicOfTerm(int term, HarmonicTerm* harmonic);

// Where a first-order term is evaluated: the observed (true) position, from the target's
// direction in the local frame, and the encoder reading; angles in radians, azimuths north_cw.
struct TermArguments {
  double observed_az = 0.0, observed_el = 0.0;
  double encoder_az = 0.0, encoder_el = 0.0;
};

// The correction (dA, dE in radians) of a unit (1 rad) coefficient of `term` at `at`.
void FirstOrderBasis(int term, const TermArguments& at, double* d_az, double* d_el);

// The factor that turns a term's value into TPOINT's S=0, E=90 convention (a file whose azimuth
// is A_file = 180 deg - A): TPOINT evaluates its harmonics at 180 deg - (the file's azimuth),
// which for such a file is A itself, and its azimuth corrections along the file's azimuth.
// So an azimuth component of frequency k contributes (-1)^(k+1) (sine) or (-1)^k (cosine), and
// an A or S result a further -1; ACEC keeps its sign, ACES changes it, ECEC ECES keep theirs.
// 0 for NRX and NRY: the mirrored azimuth turns a right Nasmyth into a left one. Derived, not
// checked against a published S=0 fit (docs/terms.md).
double FirstOrderSouthZeroSign(int term);

// The fitted or given values of a calibration's first-order terms, in the order listed.
struct FirstOrderTerms {
  std::vector<int> ids;
  std::vector<double> arcsec;
  bool Any() const;
  bool Has(int term) const;
  double Value(int term) const;  // 0 when absent
  void Set(int term, double value_arcsec);
  // The correction (radians) at `at`: the sum over the terms.
  void Correction(const TermArguments& at, double* d_az, double* d_el) const;
};

}  // namespace eocal

#endif  // EOCAL_FIRST_ORDER_TERMS_H_
