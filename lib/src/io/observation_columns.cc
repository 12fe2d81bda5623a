#include "eocal/observation_columns.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "base/unique_ids.h"
#include "eocal/angles.h"
#include "eocal/error.h"

namespace eocal {
namespace {

namespace lim = limits;

class ColumnReader {
 public:
  ColumnReader(const ObservationColumns& c, const ObservationColumnsOptions& o)
      : c_(c), o_(o), n_(c.gimbal_az_deg.size()) {}

  ObservationSet Build() {
    CheckShape();
    ObservationSet set;
    set.convention = o_.convention;
    set.source_name = o_.source_name;
    set.observations.resize(n_);
    if (geodetic_) frame_.emplace(*o_.station);
    for (size_t i = 0; i < n_; ++i) Row(i, &set.observations[i]);
    if (!c_.ref_sigma_m.empty()) {
      set.reference_sigma.resize(n_);
      for (size_t i = 0; i < n_; ++i)
        set.reference_sigma[i] = Sigma(i, "ref_sigma_m", c_.ref_sigma_m, set.observations[i]);
    }
    if (!c_.ref_sigma_h_m.empty()) {
      set.reference_sigma.resize(n_);
      set.reference_sigma_vertical.resize(n_);
      for (size_t i = 0; i < n_; ++i) {
        set.reference_sigma[i] = Sigma(i, "ref_sigma_h_m", c_.ref_sigma_h_m, set.observations[i]);
        set.reference_sigma_vertical[i] =
            Sigma(i, "ref_sigma_v_m", c_.ref_sigma_v_m, set.observations[i]);
      }
    }
    for (const std::string& id : c_.id) set.ids.push_back(id);  // none without an id column
    // Ids are unique, as in the CSV (cross-validation and --exclude name observations by them).
    const internal::RepeatedId repeat = internal::FindFirstRepeatedId(set.ids, 1);
    if (repeat.later >= 0)
      Fail(static_cast<size_t>(repeat.later), "id",
           "id '" + std::string(set.ids[repeat.later]) + "' is also that of row " +
               std::to_string(repeat.earlier + 1),
           "give each observation its own id (repeated sightings of one target: T1a, T1b)");
    ValidateObservations(set);
    set.validated = true;
    return set;
  }

 private:
  [[noreturn]] void Fail(size_t row, const char* column, const std::string& what,
                         const std::string& hint = "") const {
    throw Error(
        SourceLocation{o_.source_name, static_cast<int>(row + 1), 0},
        std::string("row ") + std::to_string(row + 1) + ", column '" + column + "': " + what, hint);
  }

  template <typename V>
  void CheckLength(const V& v, const char* column, bool required) const {
    if (v.empty() && !required) return;
    if (v.size() != n_)
      throw Error(o_.source_name + ": column '" + column + "' has " + std::to_string(v.size()) +
                      " values, gimbal_az_deg " + std::to_string(n_),
                  "give every column one value per observation");
  }

  void CheckShape() {
    if (n_ == 0) throw Error(o_.source_name + ": no observations", "give at least 3");
    CheckLength(c_.gimbal_el_deg, "gimbal_el_deg", true);
    for (auto [v, name] : {std::pair{&c_.gimbal_range_m, "gimbal_range_m"},
                           {&c_.ref_az_deg, "ref_az_deg"},
                           {&c_.ref_el_deg, "ref_el_deg"},
                           {&c_.ref_range_m, "ref_range_m"},
                           {&c_.ref_lat_deg, "ref_lat_deg"},
                           {&c_.ref_lon_deg, "ref_lon_deg"},
                           {&c_.ref_h_m, "ref_h_m"},
                           {&c_.weight, "weight"},
                           {&c_.ref_sigma_m, "ref_sigma_m"},
                           {&c_.ref_sigma_h_m, "ref_sigma_h_m"},
                           {&c_.ref_sigma_v_m, "ref_sigma_v_m"}})
      CheckLength(*v, name, false);
    CheckLength(c_.face, "face", false);
    CheckLength(c_.id, "id", false);
    if (c_.ref_sigma_h_m.empty() != c_.ref_sigma_v_m.empty())
      throw Error(o_.source_name + ": ref_sigma_h_m and ref_sigma_v_m go together",
                  "give both (per horizontal axis, vertical), or ref_sigma_m");
    if (!c_.ref_sigma_m.empty() && !c_.ref_sigma_h_m.empty())
      throw Error(o_.source_name + ": both ref_sigma_m and ref_sigma_h_m/ref_sigma_v_m",
                  "give one form");
    const bool local = !c_.ref_az_deg.empty() || !c_.ref_el_deg.empty();
    geodetic_ = !c_.ref_lat_deg.empty() || !c_.ref_lon_deg.empty() || !c_.ref_h_m.empty();
    const char* hint =
        "give ref_az_deg and ref_el_deg (and ref_range_m), or ref_lat_deg, ref_lon_deg and ref_h_m";
    if (local == geodetic_)
      throw Error(o_.source_name + (local ? ": both local and WGS84 references given"
                                          : ": no reference columns"),
                  hint);
    if (local && (c_.ref_az_deg.empty() || c_.ref_el_deg.empty()))
      throw Error(o_.source_name + ": ref_az_deg and ref_el_deg go together", hint);
    if (geodetic_ && (c_.ref_lat_deg.empty() || c_.ref_lon_deg.empty() || c_.ref_h_m.empty()))
      throw Error(o_.source_name + ": ref_lat_deg, ref_lon_deg and ref_h_m go together", hint);
    if (geodetic_ && !o_.station)
      throw Error(o_.source_name + ": WGS84 references need the station",
                  "give station=(LAT, LON, H)");
  }

  double In(size_t row, const char* column, double v, double lo, double hi,
            const char* hint) const {
    if (!std::isfinite(v)) Fail(row, column, "not a finite number", hint);
    if (v < lo || v > hi) {
      char buf[128];
      std::snprintf(buf, sizeof(buf), "%.10g is outside [%g, %g]", v, lo, hi);
      Fail(row, column, buf, hint);
    }
    return v;
  }

  void Row(size_t i, Observation* o) const {
    o->source_line = static_cast<int>(i + 1);
    if (!c_.face.empty()) {
      if (c_.face[i] != 1 && c_.face[i] != 2) Fail(i, "face", "must be 1 or 2");
      o->face = c_.face[i];
    }
    o->gimbal_az_deg = In(i, "gimbal_az_deg", c_.gimbal_az_deg[i], -lim::kMaxAbsAzimuthDeg,
                          lim::kMaxAbsAzimuthDeg, "azimuths are degrees");
    const bool f2 = o->face == 2;
    o->gimbal_el_deg =
        In(i, "gimbal_el_deg", c_.gimbal_el_deg[i],
           f2 ? lim::kMinFace2ElevationDeg : lim::kMinElevationDeg,
           f2 ? lim::kMaxFace2ElevationDeg : lim::kMaxElevationDeg, "elevations are degrees");
    if (!c_.gimbal_range_m.empty() && !std::isnan(c_.gimbal_range_m[i]))
      o->gimbal_range = Positive(i, "gimbal_range_m", c_.gimbal_range_m[i]);
    if (!c_.weight.empty()) {
      o->weight = In(i, "weight", c_.weight[i], 0.0, HUGE_VAL, "weights are >= 0 (0 masks)");
    }
    if (geodetic_) {
      Geodetic(i, o);
    } else {
      Local(i, o);
    }
  }

  // A survey sigma column's value (NaN: exact, as 0), of a position only.
  double Sigma(size_t i, const char* column, const std::vector<double>& values,
               const Observation& o) const {
    const double v = values[i];
    if (std::isnan(v)) return 0.0;
    In(i, column, v, 0.0, lim::kMaxRange,
       "the surveyed position's standard deviation per axis, >= 0 (NaN or 0: exact)");
    if (v > 0.0 && o.reference_is_direction)
      Fail(i, column, "a direction (no ref_range_m) has no position",
           "give NaN or 0 for a direction");
    return v;
  }

  double Positive(size_t row, const char* column, double v) const {
    In(row, column, v, 0.0, lim::kMaxRange, "ranges are > 0 (NaN: none)");
    if (!(v > 0.0)) Fail(row, column, "must be > 0", "NaN for no value");
    return v;
  }

  void Local(size_t i, Observation* o) const {
    const double az = In(i, "ref_az_deg", c_.ref_az_deg[i], -lim::kMaxAbsAzimuthDeg,
                         lim::kMaxAbsAzimuthDeg, "azimuths are degrees");
    const double el = In(i, "ref_el_deg", c_.ref_el_deg[i], lim::kMinElevationDeg,
                         lim::kMaxElevationDeg, "elevations are degrees");
    const Eigen::Vector3d u = UnitVectorFromAzEl(az, el, o_.convention);
    if (!c_.ref_range_m.empty() && !std::isnan(c_.ref_range_m[i])) {
      o->target_in_local = Positive(i, "ref_range_m", c_.ref_range_m[i]) * u;
    } else {
      o->target_in_local = u;
      o->reference_is_direction = true;
    }
  }

  void Geodetic(size_t i, Observation* o) const {
    GeodeticPosition g;
    g.lat_deg = In(i, "ref_lat_deg", c_.ref_lat_deg[i], lim::kMinLatitudeDeg, lim::kMaxLatitudeDeg,
                   "latitude in degrees");
    g.lon_deg = In(i, "ref_lon_deg", c_.ref_lon_deg[i], lim::kMinLongitudeDeg,
                   lim::kMaxLongitudeDeg, "longitude in degrees");
    g.h_m = In(i, "ref_h_m", c_.ref_h_m[i], -lim::kMaxAbsHeightM, lim::kMaxAbsHeightM,
               "ellipsoidal height in metres");
    o->target_in_local =
        ApparentTargetWithRefraction(frame_->LocalFromGeodetic(g), o_.refraction_k);
    if (!(o->target_in_local.norm() > 1e-3))
      Fail(i, "ref_lat_deg", "the reference target is at the station itself", "check the station");
  }

  const ObservationColumns& c_;
  const ObservationColumnsOptions& o_;
  size_t n_;
  bool geodetic_ = false;
  std::optional<LocalGeodeticFrame> frame_;
};

}  // namespace

ObservationSet ObservationsFromColumns(const ObservationColumns& columns,
                                       const ObservationColumnsOptions& options) {
  return ColumnReader(columns, options).Build();
}

}  // namespace eocal
