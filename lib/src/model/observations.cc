#include "eocal/observations.h"

#include <glog/logging.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "base/parallel.h"

namespace eocal {

bool ObservationSet::AllHaveGimbalRange(int num_threads) const {
  std::atomic<bool> all{!observations.empty()};
  internal::ParallelFor(size(), num_threads, [&](int begin, int end) {
    for (int i = begin; i < end && all.load(std::memory_order_relaxed); ++i)
      if (!observations[i].has_gimbal_range()) all.store(false, std::memory_order_relaxed);
  });
  return all.load();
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

void ObservationSet::DropGimbalRanges() {
  for (Observation& o : observations) o.gimbal_range = std::nan("");
}

ObservationSet ObservationSet::Subset(const std::vector<char>& keep) const {
  CHECK_EQ(keep.size(), observations.size()) << "one keep flag per observation";
  ObservationSet part;
  part.convention = convention;
  part.source_name = source_name;
  part.length_unit = length_unit;
  part.left_nasmyth = left_nasmyth;
  part.validated = validated;  // a part of a valid set is valid
  part.observations.reserve(std::count(keep.begin(), keep.end(), 1));
  for (size_t i = 0; i < observations.size(); ++i)
    if (keep[i]) part.observations.push_back(observations[i]);
  if (!reference_sigma.empty()) {
    part.reference_sigma.reserve(part.observations.size());
    for (size_t i = 0; i < observations.size(); ++i)
      if (keep[i]) part.reference_sigma.push_back(reference_sigma_of(i));
  }
  if (!reference_sigma_vertical.empty())
    for (size_t i = 0; i < observations.size(); ++i)
      if (keep[i]) part.reference_sigma_vertical.push_back(reference_sigma_vertical_of(i));
  return part;
}

void ObservationSet::Add(const Observation& o, std::string_view id, double sigma,
                         double vertical) {
  const bool separate = !std::isnan(vertical) && vertical != sigma;
  if (separate || !reference_sigma_vertical.empty()) {
    for (size_t i = reference_sigma_vertical.size(); i < observations.size(); ++i)
      reference_sigma_vertical.push_back(reference_sigma_of(i));
    reference_sigma_vertical.push_back(std::isnan(vertical) ? sigma : vertical);
  }
  observations.push_back(o);
  if (sigma != 0.0 || separate || !reference_sigma.empty()) {
    reference_sigma.resize(observations.size() - 1, 0.0);
    reference_sigma.push_back(sigma);
  }
  if (id.empty() && ids.empty()) return;  // no ids so far, none now
  ids.Resize(observations.size() - 1);
  ids.push_back(id);
}

bool ObservationSet::HasReferenceSigma() const {
  const auto nonzero = [](double s) { return s != 0.0; };
  return std::any_of(reference_sigma.begin(), reference_sigma.end(), nonzero) ||
         std::any_of(reference_sigma_vertical.begin(), reference_sigma_vertical.end(), nonzero);
}

std::string DescribeObservation(const ObservationSet& set, int index) {
  std::string s = "observation " + std::to_string(index + 1);
  const std::string_view id = set.id(index);
  if (!id.empty()) s += " (id '" + std::string(id) + "')";
  return s;
}

void ValidateObservations(const ObservationSet& set) {
  if (set.observations.empty()) {
    throw Error(SourceLocation{set.source_name, 0, 0}, "no observations",
                "the file needs a header line and at least 3 observation lines");
  }
  if (!set.reference_sigma.empty() && set.reference_sigma.size() != set.observations.size())
    throw Error(SourceLocation{set.source_name, 0, 0},
                std::to_string(set.reference_sigma.size()) + " reference sigmas for " +
                    std::to_string(set.size()) + " observations",
                "give one per observation (0 for an exact reference), or none");
  if (!set.reference_sigma_vertical.empty() &&
      set.reference_sigma_vertical.size() != set.observations.size())
    throw Error(SourceLocation{set.source_name, 0, 0},
                std::to_string(set.reference_sigma_vertical.size()) +
                    " vertical reference sigmas for " + std::to_string(set.size()) +
                    " observations",
                "give one per observation, or none");
  for (int i = 0; i < set.size(); ++i) {
    const Observation& o = set.observations[i];
    auto where = [&] { return SourceLocation{set.source_name, o.source_line, 0}; };
    auto fail = [&](const std::string& what, const std::string& hint) {
      throw Error(where(), DescribeObservation(set, i) + ": " + what, hint);
    };
    if (!std::isfinite(o.gimbal_az_deg) || !std::isfinite(o.gimbal_el_deg))
      fail("gimbal angle is not finite", "give azimuth and elevation in degrees");
    if (std::abs(o.gimbal_az_deg) > limits::kMaxAbsAzimuthDeg)
      fail("gimbal azimuth " + std::to_string(o.gimbal_az_deg) + " is outside [-360, 360] deg",
           "azimuths are degrees; check the unit (radians?) and the column");
    if (o.face != 1 && o.face != 2)
      fail("face must be 1 or 2", "face 2 is the plunged position (az + 180, 180 - el)");
    const double el_lo = o.face == 2 ? limits::kMinFace2ElevationDeg : limits::kMinElevationDeg;
    const double el_hi = o.face == 2 ? limits::kMaxFace2ElevationDeg : limits::kMaxElevationDeg;
    if (o.gimbal_el_deg < el_lo || o.gimbal_el_deg > el_hi)
      fail("gimbal elevation " + std::to_string(o.gimbal_el_deg) + " is outside [" +
               std::to_string(el_lo) + ", " + std::to_string(el_hi) + "] deg for face " +
               std::to_string(o.face),
           "elevations are degrees above the horizontal (face 2 reads 180 - el)");
    if (!std::isnan(o.gimbal_range) && !(std::isfinite(o.gimbal_range) && o.gimbal_range > 0.0 &&
                                         o.gimbal_range <= limits::kMaxRange))
      fail("gimbal range must be a positive finite number", "leave the cell empty when unmeasured");
    if (!std::isfinite(o.weight) || o.weight < 0.0)
      fail("weight must be a finite number >= 0", "use weight > 0, or 0 to mask the observation");
    if (!o.target_in_local.allFinite()) fail("reference position is not finite", "");
    const double norm = o.target_in_local.norm();
    if (o.reference_is_direction) {
      if (std::abs(norm - 1.0) > 1e-9) fail("reference direction is not a unit vector", "");
    } else if (norm > limits::kMaxRange) {
      fail("reference target is farther than 1e12 length units",
           "check the unit of the coordinates, or give the reference as a direction");
    } else if (!(norm > 0.0)) {
      fail("reference target is at the station itself (zero distance)",
           "a reference target must be away from the station");
    }
    const double sigma = set.reference_sigma_of(i), vertical = set.reference_sigma_vertical_of(i);
    for (double s : {sigma, vertical})
      if (!(std::isfinite(s) && s >= 0.0 && s <= limits::kMaxRange))
        fail("reference sigma must be a finite number >= 0",
             "give the surveyed position's standard deviation per axis, 0 for an exact target");
    if ((sigma != 0.0 || vertical != 0.0) && o.reference_is_direction)
      fail("a direction reference has a survey sigma (a length)",
           "leave ref_sigma_m empty for a direction (a target at infinity)");
  }
}

double WeightNormalization(const ObservationSet& set) {
  double largest = 0.0;
  for (const Observation& o : set.observations) largest = std::max(largest, o.weight);
  if (!(largest > 0.0) || !std::isfinite(largest)) return 1.0;
  double sum = 0.0;  // of w / largest over the unmasked observations, in (0, n]
  int n = 0;
  for (const Observation& o : set.observations) {
    sum += o.weight / largest;
    n += !o.masked();
  }
  // 1 / mean = n / (largest * sum), as (n / sum) / largest to stay finite.
  return (static_cast<double>(n) / sum) / largest;
}

void CheckEnoughObservations(const ObservationSet& set) {
  int unmasked = 0;  // up to 3: the count beyond is not needed (and would read every observation)
  for (size_t i = 0; i < set.observations.size() && unmasked < 3; ++i)
    unmasked += !set.observations[i].masked();
  if (unmasked >= 3) return;
  throw Error(SourceLocation{set.source_name, 0, 0},
              std::to_string(unmasked) + " observation(s)" +
                  (unmasked < set.size() ? " not masked" : "") +
                  ": at least 3 well-separated reference targets are needed",
              "add observations of more targets");
}

void RethrowForSet(const ObservationSet& set, const Error& error) {
  if (!error.where().file.empty()) throw error;
  throw Error(SourceLocation{set.source_name, 0, 0}, error.message(), error.hint());
}

void ValidateObservationsOnce(const ObservationSet& set) {
  if (!set.validated) ValidateObservations(set);
}

}  // namespace eocal
