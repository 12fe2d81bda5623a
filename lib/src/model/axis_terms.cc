#include "eocal/axis_terms.h"

#include <algorithm>

namespace eocal {

const char* AxisTermName(int term) {
  static const char* const kNames[kNumAxisTerms] = {"CA", "NPAE", "TF", "TX"};
  return (term >= 0 && term < kNumAxisTerms) ? kNames[term] : "?";
}

bool AxisTerms::Any() const {
  return std::any_of(arcsec.begin(), arcsec.end(), [](double v) { return v != 0.0; });
}

}  // namespace eocal
