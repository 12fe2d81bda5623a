// One vocabulary of the quantities eocal estimates: every parameter and term has one name, one
// kind and one unit, used by the flags (--fix, --terms), the error messages, the tangent-space
// names, the JSON keys and the report alike.
//
//   name          kind            unit     JSON sigma key / term value key
//   roll          rotation angle  deg      roll_deg
//   pitch         rotation angle  deg      pitch_deg
//   yaw           rotation angle  deg      yaw_deg
//   tx, ty, tz    translation     length   tx, ty, tz          (the survey's length unit)
//   pitch_offset  pitch offset    deg      pitch_offset_deg
//   CA NPAE TF TX axis term       arcsec   value_arcsec, sigma_arcsec
//   RC            range term      m        value_m, sigma_m    (the survey's length unit)
//   RS            range term      ppm      value_ppm, sigma_ppm
//   ACEC ACES     first-order     arcsec   value_arcsec, sigma_arcsec   (encoder centring)
//   ECEC ECES     first-order     arcsec   (encoder centring)
//   NRX NRY       first-order     arcsec   (Nasmyth rotator displacement)
//   H...          first-order     arcsec   (TPOINT's harmonics, e.g. HASA2, HECE3, HZCZ2SA)
//
// The first-order terms are TPOINT's corrections dA, dE added to the encoder reading before the
// rigorous model (first_order_terms.h, docs/terms.md).
//
// Names are matched case-insensitively everywhere ("ca" is CA, "ROLL" is roll).
#ifndef EOCAL_PARAMETERS_H_
#define EOCAL_PARAMETERS_H_

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "eocal/axis_terms.h"

namespace eocal {

// The order of the 7 parameters wherever they appear as a vector or a covariance:
// roll, pitch, yaw (deg), tx, ty, tz (length unit), pitch offset d (deg).
enum ParameterIndex { kRoll = 0, kPitch, kYaw, kTx, kTy, kTz, kPitchOffset, kNumParameters };

// The terms beyond the 7 parameters: the axis terms (AxisTerm, axis_terms.h) then the laser range
// terms. kTermCA..kTermTX equal kCA..kTX.
// Then the named first-order terms (ACEC ... NRY), and from kFirstHarmonicTerm on the harmonic
// terms, each id encoding its result and components (HarmonicOfTerm(), first_order_terms.h).
enum Term {
  kTermCA = 0,
  kTermNPAE,
  kTermTF,
  kTermTX,
  kTermRC,
  kTermRS,
  kNumTerms,  // the rigorous terms: CA NPAE TF TX RC RS
  kTermACEC = kNumTerms,
  kTermACES,
  kTermECEC,
  kTermECES,
  kTermNRX,
  kTermNRY,
  kNumNamedTerms,
  kFirstHarmonicTerm = 64
};
// A first-order term (ACEC ... NRY, the harmonics): a correction added to the encoder reading.
inline bool IsFirstOrderTerm(int term) { return term >= kNumTerms; }

enum class ParameterKind {
  kRotationAngle,
  kTranslation,
  kPitchOffset,
  kAxisTerm,
  kRangeTerm,
  kFirstOrderTerm
};

struct ParameterInfo {
  const char* name;  // "roll", ..., "pitch_offset", "CA", ..., "RS"
  ParameterKind kind;
  const char* unit;      // "deg", "length", "arcsec", "m", "ppm"
  const char* json_key;  // sigma key of the 7 parameters; unit suffix of the term keys
  const char* description;
  // The largest plausible |value| in `unit` (a calibration file beyond it is rejected).
  double max_abs;
};

// A finite value within the entry's bound (|value| <= max_abs): what a calibration file, a term
// list or a simulation truth may hold.
bool IsPlausibleValue(const ParameterInfo& info, double value);

// index in ParameterIndex order.
const ParameterInfo& InfoOfParameter(int index);
// The unit of a parameter or term as shown to people: its `unit`, with "length" named by the
// survey's length unit (ObservationSet::length_unit, default "m").
std::string UnitText(const ParameterInfo& info, const std::string& length_unit);
// Any valid term id (Term, or a harmonic's id from FindTerm()).
const ParameterInfo& InfoOfTerm(int term);
// "roll", "pitch", "yaw", "tx", "ty", "tz", "pitch_offset".
const char* ParameterName(int index);
// "CA", "NPAE", "TF", "TX", "RC", "RS", "ACEC", ..., "NRY", and a harmonic's canonical name
// (frequency 1 not written: "HESE", "HASA2"). The pointer stays valid for the process.
const char* TermName(int term);
// The term named `name` (case-insensitive; TPOINT's "TX10" is TX, "HESE1" is HESE), or -1.
int FindTerm(const std::string& name);
// Why `name` is not a term (for an error message): a harmonic's grammar error, or the list.
std::string UnknownTermText(const std::string& name);

// Which terms are fitted, in the order they were listed, each with the spelling it was listed
// by (TPOINT's TX10 stays TX10 in a term list written back). terms[k] reads and sets membership.
class TermSet {
 public:
  class Ref {
   public:
    Ref(TermSet* set, int term) : set_(set), term_(term) {}
    operator bool() const { return set_->Contains(term_); }
    Ref& operator=(bool on) {
      set_->Set(term_, on);
      return *this;
    }
    // `a[x] = a[y] = true` sets both (a membership, not a reference, is assigned).
    Ref& operator=(const Ref& other) { return *this = static_cast<bool>(other); }
    Ref(const Ref&) = default;

   private:
    TermSet* set_;
    int term_;
  };
  bool operator[](int term) const { return Contains(term); }
  Ref operator[](int term) { return Ref(this, term); }
  bool Contains(int term) const;
  // Adds (at the end, with `spelling`, empty: the canonical name) or removes a term.
  void Set(int term, bool on = true, const std::string& spelling = "");
  void clear() { ids_.clear(), spellings_.clear(); }
  bool empty() const { return ids_.empty(); }
  int size() const { return static_cast<int>(ids_.size()); }
  std::vector<int>::const_iterator begin() const { return ids_.begin(); }
  std::vector<int>::const_iterator end() const { return ids_.end(); }
  // The spelling the term was listed by (its canonical name when not listed).
  std::string Spelling(int term) const;
  bool operator==(const TermSet& o) const { return ids_ == o.ids_; }
  bool operator!=(const TermSet& o) const { return !(*this == o); }

 private:
  std::vector<int> ids_;
  std::vector<std::string> spellings_;
};
bool AnyTerm(const TermSet& terms);
bool AnyAxisTerm(const TermSet& terms);
bool AnyRangeTerm(const TermSet& terms);
bool AnyFirstOrderTerm(const TermSet& terms);

// Parses a comma-separated list of term names (case-insensitive) into *terms: CA, NPAE, TF, TX,
// RC, RS, the first-order terms and the harmonics. IA, IE, AN, AW are rejected with an explanation
// (they are the rotation and the pitch offset), so are unknown names. Returns false and sets *error
// on failure.
bool ParseTermList(const std::string& list, TermSet* terms, std::string* error);
// Parses "NAME:VALUE,..." (a term's value in its unit, e.g. "HASA2:1.5,HESE:-20,CA:30") into
// (term, value) pairs in the listed order; every name once, every value finite and within the
// term's bound. Returns false and sets *error on failure.
bool ParseTermValues(const std::string& list, std::vector<std::pair<int, double>>* values,
                     std::string* error);
// "CA, NPAE, TF, TX, RC, RS, ACEC, ACES, ECEC, ECES, NRX, NRY and TPOINT's harmonics H...".
std::string TermNamesText();

// Parameters and terms held fixed at their initial values.
struct FixedParameters {
  bool rotation = false;
  std::array<bool, 3> translation{};  // tx, ty, tz
  bool pitch_offset = false;
  // TPOINT's "=IE" (--fix=IE): the pitch offset held at 0, not at its initial guess.
  bool pitch_offset_at_zero = false;
  TermSet terms{};

  bool IsFixed(int parameter_index) const;  // ParameterIndex
  bool Any() const;
  // Parses a comma-separated list (case-insensitive) of "rotation", "translation", "tx", "ty",
  // "tz", "pitch_offset", TPOINT's "IE" (the pitch offset held at 0) and the term names. Returns
  // false and sets *error for an unknown name.
  bool Parse(const std::string& list, std::string* error);
};
// "rotation, translation, tx, ty, tz, pitch_offset, CA, NPAE, ...; and IE (...)".
std::string FixableNamesText();

// One parameter's one-sigma uncertainty, or the reason it has none.
struct ParameterSigma {
  std::optional<double> value;  // in the parameter's unit (ParameterInfo::unit)
  std::string reason;           // why value is empty (e.g. "not determined by the data")
};

// A fitted term: its value and one sigma in the term's unit (InfoOfTerm(term).unit).
struct TermEstimate {
  int term = kTermCA;  // Term
  double value = 0.0;
  ParameterSigma sigma;
  std::string spelling;  // as the user listed it (TX10), empty: name()
  const char* name() const { return TermName(term); }
  const char* unit() const { return InfoOfTerm(term).unit; }
  // value / sigma (TPOINT's significance), when a positive sigma exists.
  std::optional<double> t_statistic() const;
};

// The estimate of `term` in `terms`, or null.
const TermEstimate* FindTermEstimate(const std::vector<TermEstimate>& terms, int term);

// A term's value or sigma for people (the summary, the report): four decimals, or three
// significant digits below 1e-3 in magnitude (a TX of 4.5e-7 arcsec is not "-0.0000"); "n/a"
// when not finite.
std::string FormatTermNumber(double v);

}  // namespace eocal

#endif  // EOCAL_PARAMETERS_H_
