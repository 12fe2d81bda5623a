#include "eocal/parameters.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace eocal {
namespace {

using K = ParameterKind;

const ParameterInfo kParameters[kNumParameters] = {
    {"roll", K::kRotationAngle, "deg", "roll_deg", "rotation about the gimbal x axis (X-Y-Z Euler)",
     360.0},
    {"pitch", K::kRotationAngle, "deg", "pitch_deg", "rotation about the y axis (X-Y-Z Euler)",
     360.0},
    {"yaw", K::kRotationAngle, "deg", "yaw_deg", "rotation about the z axis (X-Y-Z Euler)", 360.0},
    {"tx", K::kTranslation, "length", "tx", "sensor origin offset, gimbal x", 1e9},
    {"ty", K::kTranslation, "length", "ty", "sensor origin offset, gimbal y", 1e9},
    {"tz", K::kTranslation, "length", "tz", "sensor origin offset, gimbal z", 1e9},
    {"pitch_offset", K::kPitchOffset, "deg", "pitch_offset_deg", "added to the elevation reading",
     180.0},
};

const ParameterInfo kTerms[kNumTerms] = {
    {"CA", K::kAxisTerm, "arcsec", "arcsec", "collimation", 36000.0},
    {"NPAE", K::kAxisTerm, "arcsec", "arcsec", "axes non-perpendicularity", 36000.0},
    {"TF", K::kAxisTerm, "arcsec", "arcsec", "tube flexure, cos E", 36000.0},
    {"TX", K::kAxisTerm, "arcsec", "arcsec", "elevation term, cot E", 36000.0},
    {"RC", K::kRangeTerm, "length", "m", "laser range constant, length unit", 1e6},
    {"RS", K::kRangeTerm, "ppm", "ppm", "laser range scale", 1e6},
};

std::string Upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
  return s;
}

// Calls fn(name) for each non-empty, trimmed, comma-separated name; stops at the first false.
template <typename Fn>
bool ForEachName(const std::string& list, Fn fn, std::string* error) {
  // An empty list names nothing; in a list, every item is a name, each once (case-insensitive).
  if (list.find_first_not_of(" \t") == std::string::npos) return true;
  std::vector<std::string> seen;
  size_t start = 0;
  while (start <= list.size()) {
    size_t comma = list.find(',', start);
    if (comma == std::string::npos) comma = list.size();
    std::string name = list.substr(start, comma - start);
    start = comma + 1;
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    if (name.empty()) {
      *error = "an empty name in the list '" + list + "' (names are separated by single commas)";
      return false;
    }
    const std::string upper = Upper(name);
    if (std::find(seen.begin(), seen.end(), upper) != seen.end()) {
      *error = name + " is listed twice in '" + list + "'";
      return false;
    }
    seen.push_back(upper);
    if (!fn(name)) return false;
  }
  return true;
}

bool IsIndexOrTilt(const std::string& upper, std::string* error) {
  if (upper != "IA" && upper != "IE" && upper != "AN" && upper != "AW") return false;
  *error = upper +
           " is already one of the 7 parameters (IA ~ yaw, IE ~ pitch offset, AN ~ -roll, AW ~ "
           "-pitch in north_cw): do not list it";
  return true;
}

}  // namespace

bool IsPlausibleValue(const ParameterInfo& info, double value) {
  return std::isfinite(value) && std::abs(value) <= info.max_abs;
}

const ParameterInfo& InfoOfParameter(int index) { return kParameters[index]; }
const ParameterInfo& InfoOfTerm(int term) { return kTerms[term]; }

std::string UnitText(const ParameterInfo& info, const std::string& length_unit) {
  return info.unit == std::string("length") ? length_unit : info.unit;
}

const char* ParameterName(int index) {
  return (index >= 0 && index < kNumParameters) ? kParameters[index].name : "?";
}

const char* TermName(int term) { return (term >= 0 && term < kNumTerms) ? kTerms[term].name : "?"; }

int FindTerm(const std::string& name) {
  const std::string upper = Upper(name);
  for (int k = 0; k < kNumTerms; ++k)
    if (upper == kTerms[k].name) return k;
  return -1;
}

bool AnyTerm(const TermSet& terms) {
  return std::any_of(terms.begin(), terms.end(), [](bool b) { return b; });
}
bool AnyAxisTerm(const TermSet& terms) {
  return std::any_of(terms.begin(), terms.begin() + kNumAxisTerms, [](bool b) { return b; });
}
bool AnyRangeTerm(const TermSet& terms) { return terms[kTermRC] || terms[kTermRS]; }

std::string TermNamesText() {
  std::string text;
  for (const ParameterInfo& t : kTerms) text += std::string(text.empty() ? "" : ", ") + t.name;
  return text;
}

bool ParseTermList(const std::string& list, TermSet* terms, std::string* error) {
  terms->fill(false);
  return ForEachName(
      list,
      [&](const std::string& name) {
        if (IsIndexOrTilt(Upper(name), error)) return false;
        const int k = FindTerm(name);
        if (k < 0) {
          *error = "unknown term '" + name + "' (terms: " + TermNamesText() + ")";
          return false;
        }
        (*terms)[k] = true;
        return true;
      },
      error);
}

bool FixedParameters::IsFixed(int k) const {
  if (k == kRoll || k == kPitch || k == kYaw) return rotation;
  if (k >= kTx && k <= kTz) return translation[k - kTx];
  if (k == kPitchOffset) return pitch_offset;
  return false;
}

bool FixedParameters::Any() const {
  return rotation || pitch_offset || AnyTerm(terms) ||
         std::any_of(translation.begin(), translation.end(), [](bool b) { return b; });
}

std::string FixableNamesText() {
  return "rotation, translation, tx, ty, tz, pitch_offset, " + TermNamesText();
}

bool FixedParameters::Parse(const std::string& list, std::string* error) {
  return ForEachName(
      list,
      [&](const std::string& name) {
        std::string lower = name;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        if (lower == "rotation") {
          rotation = true;
        } else if (lower == "translation") {
          translation.fill(true);
        } else if (lower == "tx" || lower == "ty" || lower == "tz") {
          translation[lower[1] - 'x'] = true;
        } else if (lower == "pitch_offset") {
          pitch_offset = true;
        } else if (FindTerm(name) >= 0) {
          terms[FindTerm(name)] = true;
        } else {
          if (!IsIndexOrTilt(Upper(name), error))
            *error = "unknown parameter '" + name + "' (fixable: " + FixableNamesText() + ")";
          return false;
        }
        return true;
      },
      error);
}

std::optional<double> TermEstimate::t_statistic() const {
  if (!sigma.value || !(*sigma.value > 0.0)) return std::nullopt;
  return value / *sigma.value;
}

const TermEstimate* FindTermEstimate(const std::vector<TermEstimate>& terms, int term) {
  for (const TermEstimate& t : terms)
    if (t.term == term) return &t;
  return nullptr;
}

std::string FormatTermNumber(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof(buf), v != 0.0 && std::abs(v) < 1e-3 ? "%.3g" : "%.4f", v);
  return buf;
}

}  // namespace eocal
