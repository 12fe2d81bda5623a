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
enum Term { kTermCA = 0, kTermNPAE, kTermTF, kTermTX, kTermRC, kTermRS, kNumTerms };

enum class ParameterKind { kRotationAngle, kTranslation, kPitchOffset, kAxisTerm, kRangeTerm };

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
// term in Term order.
const ParameterInfo& InfoOfTerm(int term);
// "roll", "pitch", "yaw", "tx", "ty", "tz", "pitch_offset".
const char* ParameterName(int index);
// "CA", "NPAE", "TF", "TX", "RC", "RS".
const char* TermName(int term);
// The term named `name` (case-insensitive), or -1.
int FindTerm(const std::string& name);

// Which terms are fitted (Term order).
using TermSet = std::array<bool, kNumTerms>;
bool AnyTerm(const TermSet& terms);
bool AnyAxisTerm(const TermSet& terms);
bool AnyRangeTerm(const TermSet& terms);

// Parses a comma-separated list of term names (case-insensitive) into *terms: CA, NPAE, TF, TX,
// RC, RS. IA, IE, AN, AW are rejected with an explanation (they are the rotation and the pitch
// offset), so are unknown names. Returns false and sets *error on failure.
bool ParseTermList(const std::string& list, TermSet* terms, std::string* error);
// "CA, NPAE, TF, TX, RC, RS".
std::string TermNamesText();

// Parameters and terms held fixed at their initial values.
struct FixedParameters {
  bool rotation = false;
  std::array<bool, 3> translation{};  // tx, ty, tz
  bool pitch_offset = false;
  TermSet terms{};

  bool IsFixed(int parameter_index) const;  // ParameterIndex
  bool Any() const;
  // Parses a comma-separated list (case-insensitive) of "rotation", "translation", "tx", "ty",
  // "tz", "pitch_offset" and the term names. Returns false and sets *error for an unknown name.
  bool Parse(const std::string& list, std::string* error);
};
// "rotation, translation, tx, ty, tz, pitch_offset, CA, NPAE, TF, TX, RC, RS".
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
