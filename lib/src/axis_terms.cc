#include "eocal/axis_terms.h"

#include <algorithm>
#include <cctype>

namespace eocal {

const char* AxisTermName(int term) {
  static const char* const kNames[kNumAxisTerms] = {"CA", "NPAE", "TF", "TX"};
  return (term >= 0 && term < kNumAxisTerms) ? kNames[term] : "?";
}

bool AxisTerms::Any() const {
  return std::any_of(arcsec.begin(), arcsec.end(), [](double v) { return v != 0.0; });
}

bool ParseAxisTermList(const std::string& list, std::array<bool, kNumAxisTerms>* enabled,
                       std::string* error) {
  enabled->fill(false);
  size_t start = 0;
  while (start <= list.size()) {
    size_t comma = list.find(',', start);
    if (comma == std::string::npos) comma = list.size();
    std::string name = list.substr(start, comma - start);
    start = comma + 1;
    name.erase(std::remove(name.begin(), name.end(), ' '), name.end());
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return std::toupper(c); });
    if (name.empty()) continue;
    if (name == "IA" || name == "IE" || name == "AN" || name == "AW") {
      *error = name +
               " is already one of the 7 parameters (IA ~ yaw, IE ~ pitch offset, AN ~ -roll, "
               "AW ~ -pitch in north_cw): do not list it";
      return false;
    }
    bool found = false;
    for (int k = 0; k < kNumAxisTerms; ++k) {
      if (name == AxisTermName(k)) {
        (*enabled)[k] = true;
        found = true;
      }
    }
    if (!found) {
      *error = "unknown term '" + name + "' (terms: CA, NPAE, TF, TX)";
      return false;
    }
  }
  return true;
}

}  // namespace eocal
