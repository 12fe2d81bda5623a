#include "eocal/observations.h"

#include <cmath>

namespace eocal {

bool ObservationSet::AllHaveGimbalRange() const {
  for (const Observation& o : observations)
    if (!o.has_gimbal_range()) return false;
  return !observations.empty();
}

bool ObservationSet::AnyHasGimbalRange() const {
  for (const Observation& o : observations)
    if (o.has_gimbal_range()) return true;
  return false;
}

bool ObservationSet::AllReferencesAreDirections() const {
  for (const Observation& o : observations)
    if (!o.reference_is_direction) return false;
  return !observations.empty();
}

bool ObservationSet::AnyReferenceIsDirection() const {
  for (const Observation& o : observations)
    if (o.reference_is_direction) return true;
  return false;
}

std::string DescribeObservation(const ObservationSet& set, int index) {
  const Observation& o = set.observations[index];
  std::string s = "observation " + std::to_string(index + 1);
  if (!o.id.empty()) s += " (id '" + o.id + "')";
  return s;
}

void ValidateObservations(const ObservationSet& set) {
  if (set.observations.empty()) {
    throw Error(SourceLocation{set.source_name, 0, 0}, "no observations",
                "the file needs a header line and at least 3 observation lines");
  }
  for (int i = 0; i < set.size(); ++i) {
    const Observation& o = set.observations[i];
    auto where = [&] { return SourceLocation{set.source_name, o.source_line, 0}; };
    auto fail = [&](const std::string& what, const std::string& hint) {
      throw Error(where(), DescribeObservation(set, i) + ": " + what, hint);
    };
    if (!std::isfinite(o.gimbal_az_deg) || !std::isfinite(o.gimbal_el_deg))
      fail("gimbal angle is not finite", "give azimuth and elevation in degrees");
    if (o.gimbal_az_deg < -360.0 || o.gimbal_az_deg > 360.0)
      fail("gimbal azimuth " + std::to_string(o.gimbal_az_deg) + " is outside [-360, 360] deg",
           "azimuths are degrees; check the unit (radians?) and the column");
    if (o.gimbal_el_deg < -90.0 || o.gimbal_el_deg > 90.0)
      fail("gimbal elevation " + std::to_string(o.gimbal_el_deg) + " is outside [-90, 90] deg",
           "elevations are degrees above the horizontal");
    if (!std::isnan(o.gimbal_range) && !(std::isfinite(o.gimbal_range) && o.gimbal_range > 0.0))
      fail("gimbal range must be a positive finite number", "leave the cell empty when unmeasured");
    if (!std::isfinite(o.weight) || o.weight <= 0.0)
      fail("weight must be a positive finite number",
           "use weight > 0; drop an observation instead of weighting it 0");
    if (!o.target_in_local.allFinite()) fail("reference position is not finite", "");
    const double norm = o.target_in_local.norm();
    if (o.reference_is_direction) {
      if (std::abs(norm - 1.0) > 1e-9) fail("reference direction is not a unit vector", "");
    } else if (!(norm > 0.0)) {
      fail("reference target is at the station itself (zero distance)",
           "a reference target must be away from the station");
    }
  }
}

}  // namespace eocal
