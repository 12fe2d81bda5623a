#include "eocal/parameters.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "eocal/first_order_terms.h"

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

// The named terms in Term order: the rigorous ones, then the named first-order ones.
const ParameterInfo kTerms[kNumNamedTerms] = {
    {"CA", K::kAxisTerm, "arcsec", "arcsec", "collimation", 36000.0},
    {"NPAE", K::kAxisTerm, "arcsec", "arcsec", "axes non-perpendicularity", 36000.0},
    {"TF", K::kAxisTerm, "arcsec", "arcsec", "tube flexure, cos E", 36000.0},
    {"TX", K::kAxisTerm, "arcsec", "arcsec", "elevation term, cot E", 36000.0},
    {"RC", K::kRangeTerm, "length", "m", "laser range constant, length unit", 1e6},
    {"RS", K::kRangeTerm, "ppm", "ppm", "laser range scale", 1e6},
    {"ACEC", K::kFirstOrderTerm, "arcsec", "arcsec", "azimuth encoder centring, cos", 36000.0},
    {"ACES", K::kFirstOrderTerm, "arcsec", "arcsec", "azimuth encoder centring, sin", 36000.0},
    {"ECEC", K::kFirstOrderTerm, "arcsec", "arcsec", "elevation encoder centring, cos", 36000.0},
    {"ECES", K::kFirstOrderTerm, "arcsec", "arcsec", "elevation encoder centring, sin", 36000.0},
    {"NRX", K::kFirstOrderTerm, "arcsec", "arcsec", "Nasmyth rotator displacement, horizontal",
     36000.0},
    {"NRY", K::kFirstOrderTerm, "arcsec", "arcsec", "Nasmyth rotator displacement, vertical",
     36000.0},
};

// The harmonics' entries, made on first use and kept for the process (stable addresses).
class HarmonicInfos {
 public:
  const ParameterInfo& Of(int term) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = index_.find(term);
    if (it != index_.end()) return infos_[it->second];
    HarmonicTerm h;
    HarmonicOfTerm(term, &h);
    names_.push_back(HarmonicName(h));
    infos_.push_back({names_.back().c_str(), K::kFirstOrderTerm, "arcsec", "arcsec",
                      "TPOINT harmonic", 36000.0});
    index_[term] = infos_.size() - 1;
    return infos_.back();
  }

 private:
  std::mutex mutex_;
  std::deque<std::string> names_;
  std::deque<ParameterInfo> infos_;
  std::unordered_map<int, size_t> index_;
};

HarmonicInfos& Harmonics() {
  static HarmonicInfos* infos = new HarmonicInfos;  // never destroyed: names outlive statics
  return *infos;
}

const ParameterInfo kUnknownTerm = {"?", K::kFirstOrderTerm, "arcsec", "arcsec", "?", 0.0};

bool IsValidTerm(int term) {
  HarmonicTerm h;
  return (term >= 0 && term < kNumNamedTerms) || HarmonicOfTerm(term, &h);
}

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
const ParameterInfo& InfoOfTerm(int term) {
  if (term >= 0 && term < kNumNamedTerms) return kTerms[term];
  return IsValidTerm(term) ? Harmonics().Of(term) : kUnknownTerm;
}

std::string UnitText(const ParameterInfo& info, const std::string& length_unit) {
  return info.unit == std::string("length") ? length_unit : info.unit;
}

const char* ParameterName(int index) {
  return (index >= 0 && index < kNumParameters) ? kParameters[index].name : "?";
}

const char* TermName(int term) { return IsValidTerm(term) ? InfoOfTerm(term).name : "?"; }

int FindTerm(const std::string& name) {
  const std::string upper = Upper(name);
  for (int k = 0; k < kNumNamedTerms; ++k)
    if (upper == kTerms[k].name) return k;
  if (upper == "TX10") return kTermTX;  // TPOINT's spelling of TX
  HarmonicTerm h;
  std::string error;
  return !upper.empty() && upper[0] == 'H' && ParseHarmonic(upper, &h, &error) ? HarmonicTermId(h)
                                                                               : -1;
}

namespace {

// True when `name` is meant as a harmonic (H and more) but breaks its grammar; *error says how.
bool IsMalformedHarmonic(const std::string& name, std::string* error) {
  const std::string upper = Upper(name);
  HarmonicTerm h;
  return upper.size() > 1 && upper[0] == 'H' && !ParseHarmonic(upper, &h, error);
}

}  // namespace

std::string UnknownTermText(const std::string& name) {
  std::string error;
  if (IsMalformedHarmonic(name, &error)) return error;
  return "unknown term '" + name + "' (terms: " + TermNamesText() + ")";
}

bool TermSet::Contains(int term) const {
  return std::find(ids_.begin(), ids_.end(), term) != ids_.end();
}

void TermSet::Set(int term, bool on, const std::string& spelling) {
  const auto it = std::find(ids_.begin(), ids_.end(), term);
  if (on && it == ids_.end()) {
    ids_.push_back(term);
    spellings_.push_back(spelling.empty() ? TermName(term) : Upper(spelling));
  } else if (!on && it != ids_.end()) {
    spellings_.erase(spellings_.begin() + (it - ids_.begin()));
    ids_.erase(it);
  }
}

std::string TermSet::Spelling(int term) const {
  const auto it = std::find(ids_.begin(), ids_.end(), term);
  return it == ids_.end() ? TermName(term) : spellings_[it - ids_.begin()];
}

bool AnyTerm(const TermSet& terms) { return !terms.empty(); }
bool AnyAxisTerm(const TermSet& terms) {
  return std::any_of(terms.begin(), terms.end(), [](int k) { return k < kNumAxisTerms; });
}
bool AnyRangeTerm(const TermSet& terms) { return terms[kTermRC] || terms[kTermRS]; }
bool AnyFirstOrderTerm(const TermSet& terms) {
  return std::any_of(terms.begin(), terms.end(), [](int k) { return IsFirstOrderTerm(k); });
}

std::string TermNamesText() {
  std::string text;
  for (const ParameterInfo& t : kTerms) text += std::string(text.empty() ? "" : ", ") + t.name;
  return text + " and TPOINT's harmonics H... (docs/terms.md)";
}

bool ParseTermList(const std::string& list, TermSet* terms, std::string* error) {
  terms->clear();
  return ForEachName(
      list,
      [&](const std::string& name) {
        if (IsIndexOrTilt(Upper(name), error)) return false;
        const int k = FindTerm(name);
        if (k < 0) {
          *error = UnknownTermText(name);
          return false;
        }
        if ((*terms)[k]) {
          *error = name + " is listed twice in '" + list + "' (as " + terms->Spelling(k) + ")";
          return false;
        }
        terms->Set(k, true, name);
        return true;
      },
      error);
}

bool ParseTermValues(const std::string& list, std::vector<std::pair<int, double>>* values,
                     std::string* error) {
  values->clear();
  std::vector<std::string> names;
  return ForEachName(
      list,
      [&](const std::string& item) {
        const size_t colon = item.find(':');
        const std::string name = item.substr(0, colon);
        if (colon == std::string::npos) {
          *error = "'" + item + "': expected NAME:VALUE (e.g. HASA2:1.5)";
          return false;
        }
        const int k = FindTerm(name);
        if (k < 0) {
          *error = UnknownTermText(name);
          return false;
        }
        for (const auto& [term, value] : *values)
          if (term == k) {
            *error = name + " is given twice in '" + list + "'";
            return false;
          }
        const std::string text = item.substr(colon + 1);
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end == nullptr || *end != '\0' || !IsPlausibleValue(InfoOfTerm(k), v)) {
          *error = "'" + item + "': the value must be a finite number within +-" +
                   FormatTermNumber(InfoOfTerm(k).max_abs) + " " + InfoOfTerm(k).unit;
          return false;
        }
        values->push_back({k, v});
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
  return "rotation, translation, tx, ty, tz, pitch_offset, " + TermNamesText() +
         "; and IE (TPOINT's =IE: the pitch offset held at 0)";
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
        } else if (lower == "ie") {  // TPOINT's =IE: held at 0
          pitch_offset = pitch_offset_at_zero = true;
        } else if (FindTerm(name) >= 0) {
          terms.Set(FindTerm(name), true, name);
        } else {
          if (!IsIndexOrTilt(Upper(name), error) && !IsMalformedHarmonic(name, error))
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
