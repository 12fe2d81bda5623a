// The `eocal` Python module: what an eocal.Observations offers beyond its construction (eocal_
// python.cc): every column as an array, slicing (obs[mask], obs[10:20], obs[[1, 5]]), pickling, and
// pandas DataFrames (when pandas is installed).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "eocal/eocal.h"

namespace py = pybind11;

namespace {

using eocal::Observation;
using eocal::ObservationSet;

// The observations `indices` of `set`, with their ids.
ObservationSet Take(const ObservationSet& set, const std::vector<py::ssize_t>& indices) {
  ObservationSet part;
  part.convention = set.convention;
  part.source_name = set.source_name;
  part.length_unit = set.length_unit;
  part.left_nasmyth = set.left_nasmyth;
  part.observations.reserve(indices.size());
  for (py::ssize_t i : indices)
    part.Add(set.observations[i], set.id(i), set.reference_sigma_of(i),
             set.reference_sigma_vertical_of(i));
  part.validated = set.validated;  // a part of a valid set is valid
  return part;
}

// The indices a key selects: a slice, an int, a boolean mask or an array of ints.
std::vector<py::ssize_t> IndicesOf(const ObservationSet& set, const py::object& key) {
  const py::ssize_t n = set.size();
  std::vector<py::ssize_t> out;
  if (py::isinstance<py::slice>(key)) {
    py::ssize_t start, stop, step, length;
    if (!key.cast<py::slice>().compute(n, &start, &stop, &step, &length))
      throw py::error_already_set();
    for (py::ssize_t k = 0; k < length; ++k) out.push_back(start + k * step);
    return out;
  }
  const py::array a = py::module_::import("numpy").attr("asarray")(key);
  if (a.dtype().kind() == 'b') {
    if (a.ndim() != 1 || a.size() != n)
      throw py::index_error("a boolean mask needs one value per observation (" + std::to_string(n) +
                            ")");
    const auto m = py::array_t<bool>(a).unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i)
      if (m(i)) out.push_back(i);
    return out;
  }
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::index_error("index observations with a slice, ints or a boolean mask");
  const auto idx = py::array_t<py::ssize_t, py::array::forcecast>(a.attr("ravel")());
  for (py::ssize_t k = 0; k < idx.size(); ++k) {
    py::ssize_t i = idx.at(k);
    if (i < 0) i += n;
    if (i < 0 || i >= n) throw py::index_error("observation index out of range");
    out.push_back(i);
  }
  return out;
}

// A column of `value` of every observation, as an array of T (double, bool, int).
template <typename T = double, typename F>
py::array_t<T> Each(const ObservationSet& set, F value) {
  py::array_t<T> out(set.size());
  auto m = out.template mutable_unchecked<1>();
  for (int i = 0; i < set.size(); ++i) m(i) = value(set.observations[i]);
  return out;
}

// The reference's azimuth, elevation (deg) and range (NaN for a direction), in the set's
// convention: the CSV's local reference columns.
double ReferenceAngle(const ObservationSet& s, const Observation& o, bool az) {
  const eocal::AzEl ae = eocal::AzElFromVector(o.target_in_local, s.convention);
  return az ? ae.az_deg : ae.el_deg;
}

// Pickled as one row of 10 doubles an observation (every field, exactly) and the ids.
constexpr int kPickleFields = 10;

// The columns that more than one view shows (the attributes, the DataFrame).
py::array_t<int> FaceColumn(const ObservationSet& s) {
  return Each<int>(s, [](const Observation& o) { return o.face; });
}

py::array_t<double> ReferenceAngleColumn(const ObservationSet& s, bool az) {
  return Each(s, [&](const Observation& o) { return ReferenceAngle(s, o, az); });
}

py::array_t<double> ReferenceRangeColumn(const ObservationSet& s) {
  return Each(s, [](const Observation& o) {
    return o.reference_is_direction ? NAN : o.target_in_local.norm();
  });
}

// The survey sigma of each reference, horizontal or vertical (0 when exact; NaN for a
// direction, as its CSV cell).
py::array_t<double> ReferenceSigmaColumn(const ObservationSet& s, bool vertical) {
  py::array_t<double> out(s.size());
  auto a = out.mutable_unchecked<1>();
  for (int i = 0; i < s.size(); ++i)
    a(i) = s.observations[i].reference_is_direction ? NAN
           : vertical                               ? s.reference_sigma_vertical_of(i)
                                                    : s.reference_sigma_of(i);
  return out;
}

py::tuple Pickle(const ObservationSet& s) {
  std::vector<double> v;
  v.reserve(s.observations.size() * kPickleFields);
  for (const Observation& o : s.observations) {
    const double row[kPickleFields] = {o.gimbal_az_deg,
                                       o.gimbal_el_deg,
                                       o.gimbal_range,
                                       o.target_in_local.x(),
                                       o.target_in_local.y(),
                                       o.target_in_local.z(),
                                       o.weight,
                                       static_cast<double>(o.source_line),
                                       static_cast<double>(o.face),
                                       o.reference_is_direction ? 1.0 : 0.0};
    v.insert(v.end(), row, row + kPickleFields);
  }
  const py::bytes raw(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  std::vector<std::string> ids;
  for (size_t i = 0; i < s.ids.size(); ++i) ids.emplace_back(s.ids[i]);
  return py::make_tuple(raw, ids, eocal::AzimuthConventionName(s.convention), s.source_name,
                        s.length_unit, s.reference_sigma, s.reference_sigma_vertical,
                        s.left_nasmyth);
}

ObservationSet Unpickle(const py::tuple& t) {
  // 5 fields up to 0.2 (no reference sigmas), 7 with them, 8 with the left Nasmyth flag.
  if (t.size() != 5 && t.size() != 7 && t.size() != 8)
    throw eocal::Error("not a pickled eocal.Observations");
  const std::string raw = t[0].cast<std::string>();
  constexpr size_t kRowBytes = kPickleFields * sizeof(double);
  if (raw.size() % kRowBytes != 0) throw eocal::Error("a damaged pickled Observations");
  ObservationSet s;
  const auto ids = t[1].cast<std::vector<std::string>>();
  const size_t n = raw.size() / kRowBytes;
  for (size_t i = 0; i < n; ++i) {
    double row[kPickleFields];
    std::memcpy(row, raw.data() + i * kRowBytes, kRowBytes);
    Observation o;
    o.gimbal_az_deg = row[0], o.gimbal_el_deg = row[1], o.gimbal_range = row[2];
    o.target_in_local = Eigen::Vector3d(row[3], row[4], row[5]);
    o.weight = row[6];
    o.source_line = static_cast<int>(row[7]);
    o.face = static_cast<std::int16_t>(row[8]);
    o.reference_is_direction = row[9] != 0.0;
    s.Add(o, i < ids.size() ? ids[i] : std::string());
  }
  if (!eocal::ParseAzimuthConvention(t[2].cast<std::string>(), &s.convention))
    throw eocal::Error("a damaged pickled Observations (azimuth)");
  s.source_name = t[3].cast<std::string>();
  s.length_unit = t[4].cast<std::string>();
  if (t.size() >= 7) {
    s.reference_sigma = t[5].cast<std::vector<double>>();
    s.reference_sigma_vertical = t[6].cast<std::vector<double>>();
  }
  if (t.size() == 8) s.left_nasmyth = t[7].cast<bool>();
  eocal::ValidateObservations(s);  // what came in a pickle is checked as any input
  return s;
}

py::object ToDataFrame(const ObservationSet& s) {
  py::module_ pandas;
  try {
    pandas = py::module_::import("pandas");
  } catch (const py::error_already_set&) {
    throw eocal::Error("to_dataframe() needs pandas", "install it (Debian: python3-pandas)");
  }
  py::dict columns;
  std::vector<std::string> ids;
  for (int i = 0; i < s.size(); ++i) ids.emplace_back(s.id(i));
  columns["id"] = ids;
  columns["gimbal_az_deg"] = Each(s, [](auto& o) { return o.gimbal_az_deg; });
  columns["gimbal_el_deg"] = Each(s, [](auto& o) { return o.gimbal_el_deg; });
  columns["gimbal_range_m"] = Each(s, [](auto& o) { return o.gimbal_range; });
  columns["ref_az_deg"] = ReferenceAngleColumn(s, true);
  columns["ref_el_deg"] = ReferenceAngleColumn(s, false);
  columns["ref_range_m"] = ReferenceRangeColumn(s);
  columns["weight"] = Each(s, [](auto& o) { return o.weight; });
  if (s.HasReferenceSigma() && s.reference_sigma_vertical.empty()) {
    columns["ref_sigma_m"] = ReferenceSigmaColumn(s, false);
  } else if (s.HasReferenceSigma()) {
    columns["ref_sigma_h_m"] = ReferenceSigmaColumn(s, false);
    columns["ref_sigma_v_m"] = ReferenceSigmaColumn(s, true);
  }
  columns["face"] = FaceColumn(s);
  return pandas.attr("DataFrame")(columns);
}

}  // namespace

void BindObservationExtras(py::class_<ObservationSet>& c) {
  c.def(
       "__getitem__",
       [](const ObservationSet& s, const py::object& key) { return Take(s, IndicesOf(s, key)); },
       "obs[mask], obs[10:20], obs[[1, 5]], obs[3]: the selected observations as Observations.")
      .def(py::pickle(&Pickle, &Unpickle))
      .def_readonly("length_unit", &ObservationSet::length_unit)
      .def_property_readonly(
          "gimbal_az_deg",
          [](const ObservationSet& s) { return Each(s, [](auto& o) { return o.gimbal_az_deg; }); })
      .def_property_readonly(
          "gimbal_el_deg",
          [](const ObservationSet& s) { return Each(s, [](auto& o) { return o.gimbal_el_deg; }); })
      .def_property_readonly(
          "gimbal_range_m",
          [](const ObservationSet& s) { return Each(s, [](auto& o) { return o.gimbal_range; }); })
      .def_property_readonly(
          "weight",
          [](const ObservationSet& s) { return Each(s, [](auto& o) { return o.weight; }); })
      .def_property_readonly("face", &FaceColumn, "1, or 2 for a plunged reading.")
      .def_property_readonly("reference_is_direction",
                             [](const ObservationSet& s) {
                               return Each<bool>(s,
                                                 [](auto& o) { return o.reference_is_direction; });
                             })
      .def_property_readonly(
          "masked",
          [](const ObservationSet& s) { return Each<bool>(s, [](auto& o) { return o.masked(); }); })
      .def_property_readonly(
          "ref_az_deg", [](const ObservationSet& s) { return ReferenceAngleColumn(s, true); },
          "The references' azimuths in the set's convention (local frame).")
      .def_property_readonly("ref_el_deg",
                             [](const ObservationSet& s) { return ReferenceAngleColumn(s, false); })
      .def_property_readonly("ref_range_m", &ReferenceRangeColumn,
                             "The references' ranges from the local origin (NaN for directions).")
      .def_property_readonly(
          "ref_sigma_m", [](const ObservationSet& s) { return ReferenceSigmaColumn(s, false); },
          "Each reference position's survey sigma per axis, horizontal with separate ones "
          "(length unit; 0: exact, NaN for directions).")
      .def_property_readonly(
          "ref_sigma_v_m", [](const ObservationSet& s) { return ReferenceSigmaColumn(s, true); },
          "Each reference position's vertical survey sigma (ref_sigma_m when isotropic).")
      .def("to_dataframe", &ToDataFrame,
           "A pandas DataFrame of the observations CSV's columns (local references: ref_az_deg, "
           "ref_el_deg, ref_range_m); Observations.from_dataframe() reads it back.")
      .def_static(
          "from_dataframe",
          [](const py::object& df, const py::kwargs& kw) {
            py::dict args;
            const py::object cols = df.attr("columns");
            for (const char* name : {"gimbal_range_m", "ref_az_deg", "ref_el_deg", "ref_range_m",
                                     "ref_lat_deg", "ref_lon_deg", "ref_h_m", "weight",
                                     "ref_sigma_m", "ref_sigma_h_m", "ref_sigma_v_m", "face", "id"})
              if (cols.attr("__contains__")(name).cast<bool>())
                args[name] = df[name].attr("to_numpy")();
            for (const auto& item : kw) args[item.first] = item.second;
            for (const char* required : {"gimbal_az_deg", "gimbal_el_deg"})
              if (!cols.attr("__contains__")(required).cast<bool>())
                throw eocal::Error(std::string("the DataFrame has no column ") + required);
            return py::module_::import("eocal").attr("Observations")(
                df["gimbal_az_deg"].attr("to_numpy")(), df["gimbal_el_deg"].attr("to_numpy")(),
                **args);
          },
          "Observations from a DataFrame with the observations CSV's columns (keywords as "
          "Observations(): azimuth, station, refraction_k).");
}
