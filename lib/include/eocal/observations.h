// Observations: what the gimbal read, and where the reference target is in the local frame.
#ifndef EOCAL_OBSERVATIONS_H_
#define EOCAL_OBSERVATIONS_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "eocal/angles.h"
#include "eocal/error.h"
#include "eocal/id_list.h"

namespace eocal {

// The value limits of every reader and of ValidateObservations() (degrees, metres, the length
// unit), in one place.
namespace limits {
inline constexpr double kMaxAbsAzimuthDeg = 360.0;
inline constexpr double kMinElevationDeg = -90.0, kMaxElevationDeg = 90.0;
// Face 2 (plunged) elevation readings: 180 - el.
inline constexpr double kMinFace2ElevationDeg = 90.0, kMaxFace2ElevationDeg = 270.0;
inline constexpr double kMinLatitudeDeg = -90.0, kMaxLatitudeDeg = 90.0;
inline constexpr double kMinLongitudeDeg = -180.0, kMaxLongitudeDeg = 360.0;
inline constexpr double kMaxAbsHeightM = 1e5;  // ellipsoidal
inline constexpr double kMaxRange = 1e12;      // ranges and target coordinates, length unit
}  // namespace limits

// One observation. Its id (user label) is kept by its set (ObservationSet::ids), not here: a
// million ids are one buffer, not a million strings.
struct Observation {
  // Gimbal readings, degrees, in the set's azimuth convention.
  double gimbal_az_deg = 0.0;
  double gimbal_el_deg = 0.0;
  // Laser range, same length unit as the reference positions; NaN when not measured.
  double gimbal_range = std::numeric_limits<double>::quiet_NaN();
  // The reference target in the local frame: a position (length unit) or, when
  // reference_is_direction, a unit direction to a target at infinity.
  Eigen::Vector3d target_in_local = Eigen::Vector3d::Zero();
  // Relative weight, >= 0 (default 1). 0 masks the observation: it is left out of every fit but
  // kept in the outputs (its residual flagged "masked").
  double weight = 1.0;
  // The line of the source file it came from (for messages); 0 when built in code.
  int source_line = 0;
  // 1, or 2 for a "plunged" reading (face II: az + 180, 180 - el for the same direction; the
  // elevation reading is then in [90, 270]). Both faces together separate CA from NPAE.
  // 16 bits (and the members in this order): an observation is 64 bytes, a million 64 MB.
  std::int16_t face = 1;
  bool reference_is_direction = false;

  bool has_gimbal_range() const { return std::isfinite(gimbal_range); }
  bool masked() const { return weight == 0.0; }
};
static_assert(sizeof(Observation) == 64, "an observation is one cache line");

struct ObservationSet {
  std::vector<Observation> observations;
  // The observations' ids: ids[i] is that of observations[i]. The list may be shorter than the
  // observations (empty when none has an id): those beyond it have none. Use id(i) and Add().
  IdList ids;
  // The convention of every azimuth in the set (gimbal readings; references were converted).
  AzimuthConvention convention = AzimuthConvention::kNorthClockwise;
  // Name of the source (file path) for messages.
  std::string source_name;
  // The name of the length unit of every length in the set (ranges, positions, T): a label the
  // reports, the JSON and Python show (`--length_unit`); the numbers are as read.
  std::string length_unit = "m";
  // A TPOINT run of a left Nasmyth focus (its option record ': ROTNL'): NRX and NRY are known
  // for a right Nasmyth only (first_order_terms.h), so a fit of them is refused.
  bool left_nasmyth = false;
  // The survey uncertainty of the reference positions (the errors-in-variables model): empty when
  // every reference is exact, else one value per observation, the standard deviation of its
  // target's surveyed position along each axis (isotropic), in the length unit; 0 for an exact
  // one. A direction's is 0. Each observed target is its own: the fit marginalises it
  // (WhiteningScales(), pointing_residual.h), so that the gimbal's parameters, their covariance
  // and every test are those of the model with the targets as parameters with priors.
  std::vector<double> reference_sigma;
  // Of a survey with separate horizontal and vertical sigmas (ref_sigma_h_m, ref_sigma_v_m):
  // empty, else one per observation, the vertical sigma; reference_sigma is then the horizontal
  // one (per horizontal axis).
  std::vector<double> reference_sigma_vertical;

  int size() const { return static_cast<int>(observations.size()); }
  // The id of observation i ("" when it has none).
  std::string_view id(size_t i) const { return i < ids.size() ? ids[i] : std::string_view(); }
  // Appends an observation with its id (may be empty) and its reference's sigma (horizontal
  // and, when `vertical` is not NaN and differs, vertical).
  void Add(const Observation& o, std::string_view id = {}, double reference_sigma = 0.0,
           double vertical = std::numeric_limits<double>::quiet_NaN());
  // The survey sigma of observation i's reference, horizontal (0 when exact), and vertical.
  double reference_sigma_of(size_t i) const {
    return i < reference_sigma.size() ? reference_sigma[i] : 0.0;
  }
  double reference_sigma_vertical_of(size_t i) const {
    return i < reference_sigma_vertical.size() ? reference_sigma_vertical[i]
                                               : reference_sigma_of(i);
  }
  // True when some reference has a survey sigma.
  bool HasReferenceSigma() const;
  // True when some observation has a non-empty id.
  bool HasIds() const { return !ids.AllEmpty(); }
  // True when the set is not empty and every observation has a laser range; on up to num_threads
  // threads (a million observations take a few milliseconds on one).
  bool AllHaveGimbalRange(int num_threads = 1) const;
  bool AnyHasGimbalRange() const;
  bool AllReferencesAreDirections() const;
  bool AnyReferenceIsDirection() const;
  // Forgets every laser range (NaN: not measured), for an angles-only calibration: Refine() with
  // RefineOptions::use_ranges = false on a set with ranges refines a copy without them (the
  // set's size again, in every refinement of a term selection or cross-validation); a caller
  // that owns the set drops them in place instead, with the same results.
  void DropGimbalRanges();
  // The observations i with keep[i] (keep has one entry per observation), in order, with their
  // reference sigmas but without their ids (what a refinement of a part of the set needs: it
  // reads no id), with the set's convention, source name and validated flag.
  ObservationSet Subset(const std::vector<char>& keep) const;

  // True when every observation passed ValidateObservations() (the readers set it). Refine() and
  // the paper's flow then do not check again; code that changes the observations afterwards must
  // reset it.
  bool validated = false;
};

// Throws eocal::Error naming the observation when a value is non-finite, a weight or range is not
// positive, an angle is out of range (azimuth outside [-360, 360], elevation outside [-90, 90]),
// a reference position is at the origin, the face is not 1 or 2, a direction is not a unit
// vector, or a reference sigma is negative, not finite or on a direction (or the list of them is
// not one per observation). Also rejects an empty set. The readers check the same limits (limits::)
// field by field, with the column in the message.
void ValidateObservations(const ObservationSet& set);
// ValidateObservations() unless set.validated.
void ValidateObservationsOnce(const ObservationSet& set);

// Weights are relative: every estimator uses w_i / mean(w) (computed without overflow for weights
// from 1e-300 to 1e300), so that scaling every weight by the same factor changes nothing. This is
// 1 / mean(w) (1 for an empty set).
double WeightNormalization(const ObservationSet& set);

// Throws eocal::Error naming the set's source when it has fewer than 3 observations that are not
// masked (no calibration can be computed).
void CheckEnoughObservations(const ObservationSet& set);
// Rethrows a geometry error of an estimator on `set` with the set's source as its location.
[[noreturn]] void RethrowForSet(const ObservationSet& set, const Error& error);

// A short human-readable name for observation `index` of `set`: its id and source line.
std::string DescribeObservation(const ObservationSet& set, int index);

}  // namespace eocal

#endif  // EOCAL_OBSERVATIONS_H_
