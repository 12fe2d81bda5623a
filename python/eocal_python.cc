// The `eocal` Python module (docs/python.md): observations from files or numpy arrays, the three
// estimators, results with numpy arrays, simulation, vectorised localisation and guidance, and
// the calibration JSON. Keyword names are those of the CLI flags and the JSON keys. The GIL is
// released while C++ works, so Python threads calibrate surveys in parallel.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "eocal/eocal.h"

namespace py = pybind11;

namespace {

using eocal::Calibration;
using eocal::CalibrationRecord;
using eocal::ObservationSet;

PyObject* g_error_type = nullptr;  // eocal.Error

eocal::AzimuthConvention ConventionOf(const std::string& name) {
  eocal::AzimuthConvention c;
  if (!eocal::ParseAzimuthConvention(name, &c))
    throw eocal::Error("invalid azimuth '" + name + "'", "use azimuth='north_cw' or 'x_ccw'");
  return c;
}

std::optional<eocal::GeodeticPosition> StationOf(const py::object& station) {
  if (station.is_none()) return std::nullopt;
  if (py::isinstance<py::str>(station)) return eocal::ParseStation(station.cast<std::string>());
  const auto v = station.cast<std::vector<double>>();
  if (v.size() != 3)
    throw eocal::Error("station needs 3 values", "give station=(lat_deg, lon_deg, h_m)");
  // Through ParseStation() for its checks, in full precision (std::to_string keeps 6 decimals).
  char text[96];
  std::snprintf(text, sizeof(text), "%.17g,%.17g,%.17g", v[0], v[1], v[2]);
  return eocal::ParseStation(text);
}

// ----- Observations -----

// A column of numbers: integers or floating point (not bool, complex, strings or objects, which a
// cast to double would turn into numbers silently).
std::vector<double> Column(const py::object& a, const char* name) {
  if (a.is_none()) return {};
  const py::array probe = py::module_::import("numpy").attr("asarray")(a);
  const char kind = probe.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw eocal::Error(std::string(name) + " must be an array of numbers, not of dtype " +
                           py::str(probe.dtype()).cast<std::string>(),
                       "give integers or floats (numpy.asarray(values, dtype=float))");
  py::array_t<double, py::array::c_style | py::array::forcecast> arr(a);
  if (arr.ndim() != 1) throw eocal::Error("a column must be a 1-D array");
  return std::vector<double>(arr.data(), arr.data() + arr.size());
}

ObservationSet MakeObservations(const py::object& gimbal_az_deg, const py::object& gimbal_el_deg,
                                const py::object& gimbal_range_m, const py::object& ref_az_deg,
                                const py::object& ref_el_deg, const py::object& ref_range_m,
                                const py::object& ref_lat_deg, const py::object& ref_lon_deg,
                                const py::object& ref_h_m, const py::object& weight,
                                const py::object& ref_sigma_m, const py::object& ref_sigma_h_m,
                                const py::object& ref_sigma_v_m, const py::object& face,
                                const py::object& id, const std::string& azimuth,
                                const py::object& station, double refraction_k) {
  eocal::ObservationColumns c;
  c.gimbal_az_deg = Column(gimbal_az_deg, "gimbal_az_deg");
  c.gimbal_el_deg = Column(gimbal_el_deg, "gimbal_el_deg");
  c.gimbal_range_m = Column(gimbal_range_m, "gimbal_range_m");
  c.ref_az_deg = Column(ref_az_deg, "ref_az_deg");
  c.ref_el_deg = Column(ref_el_deg, "ref_el_deg");
  c.ref_range_m = Column(ref_range_m, "ref_range_m");
  c.ref_lat_deg = Column(ref_lat_deg, "ref_lat_deg");
  c.ref_lon_deg = Column(ref_lon_deg, "ref_lon_deg");
  c.ref_h_m = Column(ref_h_m, "ref_h_m");
  c.weight = Column(weight, "weight");
  c.ref_sigma_m = Column(ref_sigma_m, "ref_sigma_m");
  c.ref_sigma_h_m = Column(ref_sigma_h_m, "ref_sigma_h_m");
  c.ref_sigma_v_m = Column(ref_sigma_v_m, "ref_sigma_v_m");
  if (!face.is_none()) c.face = face.cast<std::vector<int>>();
  if (!id.is_none())
    for (const py::handle& item : id) c.id.push_back(py::str(item).cast<std::string>());
  eocal::ObservationColumnsOptions o;
  o.convention = ConventionOf(azimuth);
  o.station = StationOf(station);
  o.refraction_k = refraction_k;
  return eocal::ObservationsFromColumns(c, o);
}

}  // namespace

void BindObservationExtras(py::class_<ObservationSet>& c);

namespace {

void BindObservations(py::module_& m) {
  py::class_<ObservationSet> observations(m, "Observations", R"doc(
A survey: what the gimbal read and where each reference target is.

Observations(gimbal_az_deg, gimbal_el_deg, *, gimbal_range_m=None, ref_az_deg=None,
             ref_el_deg=None, ref_range_m=None, ref_lat_deg=None, ref_lon_deg=None,
             ref_h_m=None, weight=None, ref_sigma_m=None, ref_sigma_h_m=None,
             ref_sigma_v_m=None, face=None, id=None, azimuth="north_cw", station=None,
             refraction_k=0.0)

Each column is a 1-D array with one value per observation (the observations CSV's columns,
docs/formats.md); omit the optional ones. NaN in gimbal_range_m, ref_range_m or ref_sigma_m
is a missing value. ref_sigma_m: each reference position's survey sigma per axis (length unit;
NaN or 0: exact), for the errors-in-variables fit (docs/bundle.md); or ref_sigma_h_m (per
horizontal axis) and ref_sigma_v_m (vertical) together. References are local (ref_az_deg, ref_el_deg, ref_range_m) or WGS84 (ref_lat_deg,
ref_lon_deg, ref_h_m, with station=(lat, lon, h) or "LAT,LON,H"). Invalid values raise
eocal.Error naming the column and the 1-based row (its `line`). obs[mask], obs[a:b] and
obs[[i, j]] select observations; they pickle; to_dataframe() and from_dataframe() convert to
and from pandas.)doc");
  BindObservationExtras(observations);
  observations
      .def(py::init(&MakeObservations), py::arg("gimbal_az_deg"), py::arg("gimbal_el_deg"),
           py::kw_only(), py::arg("gimbal_range_m") = py::none(),
           py::arg("ref_az_deg") = py::none(), py::arg("ref_el_deg") = py::none(),
           py::arg("ref_range_m") = py::none(), py::arg("ref_lat_deg") = py::none(),
           py::arg("ref_lon_deg") = py::none(), py::arg("ref_h_m") = py::none(),
           py::arg("weight") = py::none(), py::arg("ref_sigma_m") = py::none(),
           py::arg("ref_sigma_h_m") = py::none(), py::arg("ref_sigma_v_m") = py::none(),
           py::arg("face") = py::none(), py::arg("id") = py::none(),
           py::arg("azimuth") = "north_cw", py::arg("station") = py::none(),
           py::arg("refraction_k") = 0.0)
      .def("__len__", &ObservationSet::size)
      .def_readonly("source_name", &ObservationSet::source_name)
      .def_property_readonly(
          "azimuth",
          [](const ObservationSet& s) { return eocal::AzimuthConventionName(s.convention); })
      .def_property_readonly(
          "target_in_local",
          [](const ObservationSet& s) {
            py::array_t<double> out({s.size(), 3});
            auto m = out.mutable_unchecked<2>();
            for (int i = 0; i < s.size(); ++i)
              for (int k = 0; k < 3; ++k) m(i, k) = s.observations[i].target_in_local[k];
            return out;
          },
          "Reference positions in the local ENU frame (N x 3; unit vectors for directions).")
      .def_property_readonly("id",
                             [](const ObservationSet& s) {
                               std::vector<std::string> ids;
                               for (int i = 0; i < s.size(); ++i) ids.emplace_back(s.id(i));
                               return ids;
                             })
      .def("__repr__", [](const ObservationSet& s) {
        return "<eocal.Observations " + std::to_string(s.size()) + " from " + s.source_name +
               ", azimuth " + eocal::AzimuthConventionName(s.convention) + ">";
      });

  m.def(
      "read_observations",
      [](const std::string& path, const std::string& azimuth, const py::object& station,
         const std::string& format, double refraction_k, bool tpoint_south_zero,
         const std::vector<std::string>& exclude, const std::string& length_unit) {
        eocal::ReadObservationsOptions o;
        o.convention = ConventionOf(azimuth);
        o.station = StationOf(station);
        if (!eocal::ParseObservationFormat(format, &o.format))
          throw eocal::Error("invalid format '" + format + "'", "use auto, csv or tpoint");
        o.refraction_k = refraction_k;
        o.tpoint_south_zero = tpoint_south_zero;
        o.exclude = exclude;
        o.length_unit = length_unit;
        py::gil_scoped_release release;
        return eocal::ReadObservations(path, o);
      },
      R"doc(
Reads an observations CSV or a TPOINT file (format="auto", "csv" or "tpoint").

azimuth: the convention of every azimuth in the file, "north_cw" or "x_ccw" (the paper's).
station: (lat_deg, lon_deg, h_m) or "LAT,LON,H", for WGS84 references.
exclude: ids of observations to mask (weight 0; of a TPOINT file also its star numbers).
length_unit: the name of the file's length unit (default "m"), as `--length_unit`.
Raises eocal.Error with the file, line and column of malformed data.)doc",
      py::arg("path"), py::kw_only(), py::arg("azimuth") = "north_cw",
      py::arg("station") = py::none(), py::arg("format") = "auto", py::arg("refraction_k") = 0.0,
      py::arg("tpoint_south_zero") = false, py::arg("exclude") = std::vector<std::string>{},
      py::arg("length_unit") = "m");
}

// ----- Calibration -----

Calibration MakeCalibration(double roll_deg, double pitch_deg, double yaw_deg, double tx, double ty,
                            double tz, double pitch_offset_deg, const std::string& azimuth,
                            const py::dict& terms) {
  Calibration c = Calibration::FromParameters({roll_deg, pitch_deg, yaw_deg}, {tx, ty, tz},
                                              pitch_offset_deg, ConventionOf(azimuth));
  for (const auto& item : terms) {
    const std::string name = py::str(item.first);
    const int t = eocal::FindTerm(name);
    if (t < 0)
      throw eocal::Error("unknown term '" + name + "'", "terms: " + eocal::TermNamesText());
    c.SetTermValue(t, item.second.cast<double>());
  }
  return c;
}

py::dict TermsOf(const Calibration& c) {
  py::dict d;
  for (int t : eocal::TermIdsOf(c))
    if (c.TermValue(t) != 0.0) d[eocal::TermName(t)] = c.TermValue(t);
  return d;
}

void BindCalibration(py::module_& m) {
  py::class_<Calibration>(m, "Calibration", R"doc(
The 7-parameter calibration (and any axis and range terms):
target_in_local = R (p + T), p = rho u(az, el + d).

Calibration(roll_deg=0, pitch_deg=0, yaw_deg=0, tx=0, ty=0, tz=0, pitch_offset_deg=0,
            azimuth="north_cw", terms={})   # terms: {"CA": arcsec, ..., "RC": m, "RS": ppm})doc")
      .def(py::init(&MakeCalibration), py::kw_only(), py::arg("roll_deg") = 0.0,
           py::arg("pitch_deg") = 0.0, py::arg("yaw_deg") = 0.0, py::arg("tx") = 0.0,
           py::arg("ty") = 0.0, py::arg("tz") = 0.0, py::arg("pitch_offset_deg") = 0.0,
           py::arg("azimuth") = "north_cw", py::arg("terms") = py::dict())
      .def_readwrite("R", &Calibration::local_from_gimbal,
                     "R = local_from_gimbal, 3x3 (x_in_local = R x_in_gimbal).")
      .def_readwrite("T", &Calibration::translation_in_gimbal,
                     "T, the sensor origin offset in the gimbal frame (length unit).")
      .def_readwrite("pitch_offset_deg", &Calibration::pitch_offset_deg)
      .def_property_readonly("roll_deg", [](const Calibration& c) { return c.Euler().roll_deg; })
      .def_property_readonly("pitch_deg", [](const Calibration& c) { return c.Euler().pitch_deg; })
      .def_property_readonly("yaw_deg", [](const Calibration& c) { return c.Euler().yaw_deg; })
      .def_property_readonly(
          "euler_deg",
          [](const Calibration& c) {
            const auto e = c.Euler();
            return py::make_tuple(e.roll_deg, e.pitch_deg, e.yaw_deg);
          },
          "(roll, pitch, yaw) in degrees, X-Y-Z Euler angles of R.")
      .def_property_readonly("terms", &TermsOf, "The non-zero terms, name -> value in its unit.")
      .def_property_readonly(
          "azimuth",
          [](const Calibration& c) { return eocal::AzimuthConventionName(c.convention); })
      .def(
          "parameters",
          [](const Calibration& c) {
            py::dict d;
            const auto p = c.ParameterVector();
            for (int k = 0; k < eocal::kNumParameters; ++k)
              d[eocal::InfoOfParameter(k).json_key] = p[k];
            return d;
          },
          "The 7 parameters: roll_deg, pitch_deg, yaw_deg, tx, ty, tz, pitch_offset_deg.")
      .def(py::pickle(
          [](const Calibration& c) {
            std::vector<double> terms;
            for (int t = 0; t < eocal::kNumTerms; ++t) terms.push_back(c.TermValue(t));
            std::vector<std::pair<std::string, double>> first_order;
            for (size_t k = 0; k < c.first_order.ids.size(); ++k)
              first_order.push_back(
                  {eocal::TermName(c.first_order.ids[k]), c.first_order.arcsec[k]});
            return py::make_tuple(Eigen::Matrix3d(c.local_from_gimbal),
                                  Eigen::Vector3d(c.translation_in_gimbal), c.pitch_offset_deg,
                                  eocal::AzimuthConventionName(c.convention), terms, first_order);
          },
          [](const py::tuple& t) {
            if (t.size() != 5 && t.size() != 6)
              throw eocal::Error("not a pickled eocal.Calibration");
            Calibration c;
            c.local_from_gimbal = t[0].cast<Eigen::Matrix3d>();
            c.translation_in_gimbal = t[1].cast<Eigen::Vector3d>();
            c.pitch_offset_deg = t[2].cast<double>();
            c.convention = ConventionOf(t[3].cast<std::string>());
            const auto terms = t[4].cast<std::vector<double>>();
            for (int k = 0; k < eocal::kNumTerms && k < static_cast<int>(terms.size()); ++k)
              c.SetTermValue(k, terms[k]);
            if (t.size() == 6)
              for (const auto& [name, v] :
                   t[5].cast<std::vector<std::pair<std::string, double>>>()) {
                if (eocal::FindTerm(name) < 0)
                  throw eocal::Error("not a pickled eocal.Calibration");
                c.SetTermValue(eocal::FindTerm(name), v);
              }
            return c;
          }))
      .def("__repr__", [](const Calibration& c) {
        const auto e = c.Euler();
        const auto& t = c.translation_in_gimbal;
        char buf[256];
        std::snprintf(buf, sizeof(buf),
                      "<eocal.Calibration roll %.7f pitch %.7f yaw %.7f deg, T (%.6g, %.6g, "
                      "%.6g), pitch_offset %.7f deg, %s>",
                      e.roll_deg, e.pitch_deg, e.yaw_deg, t.x(), t.y(), t.z(), c.pitch_offset_deg,
                      eocal::AzimuthConventionName(c.convention));
        std::string s = buf;
        for (int k : eocal::TermIdsOf(c))
          if (c.TermValue(k) != 0.0)
            s.insert(s.size() - 1,
                     std::string(", ") + eocal::TermName(k) + " " + std::to_string(c.TermValue(k)));
        return s;
      });
}

}  // namespace

// The rest of the bindings (results, estimators, simulation, localisation, JSON), in
// eocal_python_estimators.cc.
void BindEstimators(py::module_& m);
void AddSignatures(py::module_& m);
void BindTools(py::module_& m);

PYBIND11_MODULE(eocal, m) {
  m.doc() = R"doc(eocal: calibration of electro-optical trackers (docs/python.md).

  obs = eocal.read_observations("survey.csv", station=(45.0, 7.0, 300.0))
  result = eocal.refine(obs, loss="cauchy", terms=["CA", "NPAE"])
  print(result.calibration, result.sigma)
  eocal.write_calibration("cal.json", result)
)doc";
  m.attr("__version__") = eocal::kVersion;
  static py::exception<eocal::Error> error(m, "Error");
  g_error_type = error.ptr();
  error.doc() =
      "An invalid input: str() is 'file:line:column: what' and the hint; the attributes file, "
      "line, column (0 when unknown), message and hint say the same separately.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const eocal::Error& e) {
      py::object instance = py::reinterpret_borrow<py::object>(g_error_type)(e.what());
      instance.attr("file") = e.where().file;
      instance.attr("line") = e.where().line;
      instance.attr("column") = e.where().column;
      instance.attr("message") = e.message();
      instance.attr("hint") = e.hint();
      PyErr_SetObject(g_error_type, instance.ptr());
    }
  });
  BindObservations(m);
  BindCalibration(m);
  BindEstimators(m);
  BindTools(m);
  AddSignatures(m);
}
