// The `eocal` Python module: simulation, and localisation and guidance vectorised over arrays.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "eocal/eocal.h"

namespace py = pybind11;

namespace {

using eocal::Calibration;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

py::tuple Simulate(const py::object& truth, int num_targets, double min_az_deg, double max_az_deg,
                   double min_el_deg, double max_el_deg, double min_range_m, double max_range_m,
                   double angle_noise_arcsec, double range_noise_m, double gps_noise_m,
                   double target_sigma_m, double outlier_fraction, double outlier_size_deg,
                   bool gimbal_ranges, bool directions, uint64_t seed) {
  eocal::SimulationOptions o;
  o.num_targets = num_targets;
  o.min_az_deg = min_az_deg, o.max_az_deg = max_az_deg;
  o.min_el_deg = min_el_deg, o.max_el_deg = max_el_deg;
  o.min_range = min_range_m, o.max_range = max_range_m;
  o.angle_noise_arcsec = angle_noise_arcsec;
  o.range_noise = range_noise_m;
  // As `eocal simulate`: target_sigma_m is declared noise (ref_sigma_m), gps_noise_m hidden.
  if (!eocal::SetPositionNoise(gps_noise_m, target_sigma_m, &o))
    throw eocal::Error("gps_noise_m and target_sigma_m are both given",
                       "give one: target_sigma_m declares the noise (ref_sigma_m), gps_noise_m "
                       "hides it from the fit");
  o.outlier_fraction = outlier_fraction;
  o.outlier_size_deg = outlier_size_deg;
  o.gimbal_ranges = gimbal_ranges;
  o.reference_ranges = !directions;
  o.seed = seed;
  std::string error;
  if (!o.IsValid(&error)) throw eocal::Error("invalid simulation options: " + error);
  // The defaults of `eocal simulate`.
  const Calibration t =
      truth.is_none() ? Calibration::FromParameters({0.1, -0.2, 12.0}, {0.15, -0.1, 0.25}, -0.05,
                                                    eocal::AzimuthConvention::kNorthClockwise)
                      : truth.cast<Calibration>();
  eocal::SimulatedSurvey s;
  {
    py::gil_scoped_release release;
    s = eocal::Simulate(o, t);
  }
  s.observations.source_name = "simulation (seed " + std::to_string(seed) + ")";
  py::array_t<bool> outliers(static_cast<py::ssize_t>(s.is_outlier.size()));
  for (size_t i = 0; i < s.is_outlier.size(); ++i) outliers.mutable_at(i) = s.is_outlier[i];
  return py::make_tuple(std::move(s.observations), s.truth, outliers);
}

void CheckSameLength(const Array& a, const Array& b, const char* na, const char* nb) {
  if (a.ndim() != 1 || b.ndim() != 1 || a.size() != b.size())
    throw eocal::Error(std::string(na) + " and " + nb + " must be 1-D arrays of the same length");
}

// Localisation (eq. 2) of every reading: an N x 3 array of target_in_local.
// Throws eocal::Error naming `name`[i] unless every value is finite and within [lo, hi].
void CheckValues(const Array& values, const char* name, double lo, double hi, const char* hint) {
  const double* v = values.data();
  for (py::ssize_t i = 0; i < values.size(); ++i) {
    if (v[i] >= lo && v[i] <= hi) continue;  // NaN fails too
    char what[160];
    if (std::isfinite(v[i]))
      std::snprintf(what, sizeof(what), "%s[%zd] = %.10g is outside [%g, %g]", name,
                    static_cast<ssize_t>(i), v[i], lo, hi);
    else
      std::snprintf(what, sizeof(what), "%s[%zd] is not a finite number", name,
                    static_cast<ssize_t>(i));
    throw eocal::Error(what, hint);
  }
}

// The calibration of an eocal.Calibration, or of anything with one (an eocal.Result from
// refine() or read_calibration()).
Calibration CalibrationOf(const py::object& c) {
  if (py::isinstance<Calibration>(c)) return c.cast<Calibration>();
  if (py::hasattr(c, "calibration")) return c.attr("calibration").cast<Calibration>();
  throw eocal::Error("calibration must be an eocal.Calibration or an eocal.Result, not " +
                         py::str(py::type::of(c).attr("__name__")).cast<std::string>(),
                     "give read_calibration(path), a result of refine(), or its .calibration");
}

// A scalar or a 1-D array as a 1-D array; *scalar true when it was a scalar.
Array AsColumn(const py::object& v, const char* name, bool* scalar) {
  const Array a = Array::ensure(v);
  if (!a) throw eocal::Error(std::string(name) + " must be a number or a 1-D array of numbers");
  *scalar = a.ndim() == 0;
  if (a.ndim() > 1) throw eocal::Error(std::string(name) + " must be a number or a 1-D array");
  return Array(py::module_::import("numpy").attr("atleast_1d")(a));
}

// Localisation (eq. 2) of every reading: N x 3 target_in_local (3 values for scalars); without
// ranges the directions (unit vectors) of star readings.
py::array_t<double> Locate(const py::object& calibration, const py::object& az_deg,
                           const py::object& el_deg, const py::object& range_m) {
  const Calibration cal = CalibrationOf(calibration);
  bool scalar_az = false, scalar_el = false, scalar_range = true;
  const Array az = AsColumn(az_deg, "az_deg", &scalar_az);
  const Array el = AsColumn(el_deg, "el_deg", &scalar_el);
  const bool directions = range_m.is_none();
  const Array range = directions ? az : AsColumn(range_m, "range_m", &scalar_range);
  CheckSameLength(az, el, "az_deg", "el_deg");
  CheckSameLength(az, range, "az_deg", "range_m");
  namespace lim = eocal::limits;
  CheckValues(az, "az_deg", -lim::kMaxAbsAzimuthDeg, lim::kMaxAbsAzimuthDeg,
              "gimbal azimuths in degrees");
  CheckValues(el, "el_deg", lim::kMinElevationDeg, lim::kMaxFace2ElevationDeg,
              "gimbal elevations in degrees (above 90: face 2, plunged)");
  if (!directions)
    CheckValues(range, "range_m", 1e-9, lim::kMaxRange, "laser ranges are > 0, in the length unit");
  const py::ssize_t n = az.size();
  py::array_t<double> out({n, py::ssize_t{3}});
  auto o = out.mutable_unchecked<2>();
  const double *a = az.data(), *e = el.data(), *r = range.data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x = directions ? eocal::DirectionInLocal(cal, a[i], e[i])
                                           : eocal::TargetInLocal(cal, {a[i], e[i], r[i]});
      for (int k = 0; k < 3; ++k) o(i, k) = x[k];
    }
  }
  if (scalar_az && scalar_el && scalar_range) return out.attr("reshape")(3);
  return out;
}

// Guidance (eq. 7) at every target (N x 3, local frame; one target as 3 values): (az_deg,
// el_deg, range) arrays, or numbers for one target.
py::tuple Point(const py::object& calibration, const py::object& target_in_local, int face) {
  const Calibration cal = CalibrationOf(calibration);
  const Array given = Array::ensure(target_in_local);
  if (!given) throw eocal::Error("target_in_local must be an N x 3 array of numbers");
  const bool single = given.ndim() == 1 && given.size() == 3;
  const Array targets = single ? Array(given.attr("reshape")(1, 3)) : given;
  if (targets.ndim() != 2 || targets.shape(1) != 3)
    throw eocal::Error("target_in_local must be an N x 3 array (east, north, up), or 3 values");
  if (face != 1 && face != 2) throw eocal::Error("face must be 1 or 2");
  {
    auto c = targets.unchecked<2>();
    for (py::ssize_t i = 0; i < c.shape(0); ++i)
      for (int k = 0; k < 3; ++k)
        if (!(std::abs(c(i, k)) <= eocal::limits::kMaxRange))
          throw eocal::Error("target_in_local[" + std::to_string(i) + ", " + std::to_string(k) +
                                 "] is not a finite coordinate within the length limit",
                             "targets in the local ENU frame, in the length unit");
    for (py::ssize_t i = 0; i < c.shape(0); ++i)
      if (eocal::IsAtSensorOrigin(cal, Eigen::Vector3d(c(i, 0), c(i, 1), c(i, 2))))
        throw eocal::Error("target_in_local[" + std::to_string(i) +
                               "] is at the sensor's origin: there is no direction to point at",
                           "a target must be away from the tracker");
  }
  const py::ssize_t n = targets.shape(0);
  py::array_t<double> az(n), el(n), range(n);
  auto t = targets.unchecked<2>();
  double *pa = az.mutable_data(), *pe = el.mutable_data(), *pr = range.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      const eocal::GimbalReading g =
          eocal::GimbalCommandForTarget(cal, Eigen::Vector3d(t(i, 0), t(i, 1), t(i, 2)), face);
      pa[i] = g.az_deg, pe[i] = g.el_deg, pr[i] = g.range;
    }
  }
  if (single) return py::make_tuple(pa[0], pe[0], pr[0]);
  return py::make_tuple(az, el, range);
}

}  // namespace

void BindGeometry(py::module_& m) {
  m.def("simulate", &Simulate, R"doc(
simulate(truth=None, *, num_targets=50, min_az_deg=0, max_az_deg=360, min_el_deg=-2,
         max_el_deg=45, min_range_m=300, max_range_m=5000, angle_noise_arcsec=5,
         range_noise_m=0.3, gps_noise_m=0, target_sigma_m=0, outlier_fraction=0,
         outlier_size_deg=1, gimbal_ranges=True, directions=False, seed=1)
         -> (Observations, Calibration truth, outlier mask)

A survey simulated from `truth` (default: the truth of `eocal simulate`), with the flags of
`eocal simulate`.)doc",
        py::arg("truth") = py::none(), py::kw_only(), py::arg("num_targets") = 50,
        py::arg("min_az_deg") = 0.0, py::arg("max_az_deg") = 360.0, py::arg("min_el_deg") = -2.0,
        py::arg("max_el_deg") = 45.0, py::arg("min_range_m") = 300.0,
        py::arg("max_range_m") = 5000.0, py::arg("angle_noise_arcsec") = 5.0,
        py::arg("range_noise_m") = 0.3, py::arg("gps_noise_m") = 0.0,
        py::arg("target_sigma_m") = 0.0, py::arg("outlier_fraction") = 0.0,
        py::arg("outlier_size_deg") = 1.0, py::arg("gimbal_ranges") = true,
        py::arg("directions") = false, py::arg("seed") = 1);
  m.def("locate", &Locate, R"doc(
locate(calibration, az_deg, el_deg, range_m=None) -> N x 3 ndarray (3 values for numbers)

Localisation (eq. 2) of gimbal readings (deg, deg, length unit; numbers or 1-D arrays): the
targets in the local ENU frame. Without range_m (star readings): the directions, unit vectors.
`calibration` is an eocal.Calibration or an eocal.Result (refine(), read_calibration()).)doc",
        py::arg("calibration"), py::arg("az_deg"), py::arg("el_deg"),
        py::arg("range_m") = py::none());
  m.def("point", &Point, R"doc(
point(calibration, target_in_local, *, face=1) -> (az_deg, el_deg, range) ndarrays

Guidance (the exact inverse, eq. 7): the gimbal commands pointing at targets given as an N x 3
array in the local ENU frame (one target as 3 values: numbers back). face=2 gives the plunged
readings. `calibration` is an eocal.Calibration or an eocal.Result.)doc",
        py::arg("calibration"), py::arg("target_in_local"), py::kw_only(), py::arg("face") = 1);
}
