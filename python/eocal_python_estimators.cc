// The `eocal` Python module: results, the estimators, simulation, localisation and guidance, the
// calibration JSON (eocal_python.cc has the module, observations and calibrations).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "eocal/eocal.h"

namespace py = pybind11;

// The keywords of refine() / calibrate() as options (defined below; eocal_python_tools.cc uses
// it for batch()).
eocal::CalibrateOptions CalibrateOptionsOf(const py::dict& kw, eocal::Method method,
                                           bool method_keyword);

namespace {

using eocal::Calibration;
using eocal::CalibrationRecord;
using eocal::ObservationSet;

struct Result {
  CalibrationRecord record;
  eocal::CalibrateSummary summary;
  bool has_summary = false;  // false for a result read from a file
};

std::string JoinList(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ",") + s;
  return out;
}

Result Run(eocal::CalibrateOptions options, const ObservationSet& set) {
  Result r;
  py::gil_scoped_release release;  // Python threads calibrate in parallel
  eocal::Calibrate(options, set, &r.record, &r.summary);
  r.has_summary = true;
  return r;
}

py::object MatrixOrNone(const std::optional<eocal::ParameterMatrix>& m) {
  if (!m) return py::none();
  return py::cast(Eigen::MatrixXd(*m));
}

template <typename F>
py::array_t<double> PerResidual(const Result& r, F value) {
  py::array_t<double> out(static_cast<py::ssize_t>(r.record.residuals.size()));
  auto m = out.mutable_unchecked<1>();
  for (size_t i = 0; i < r.record.residuals.size(); ++i) m(i) = value(r.record.residuals[i]);
  return out;
}

py::array_t<bool> Flags(const Result& r, bool eocal::ObservationResidual::*flag) {
  py::array_t<bool> out(static_cast<py::ssize_t>(r.record.residuals.size()));
  auto m = out.mutable_unchecked<1>();
  for (size_t i = 0; i < r.record.residuals.size(); ++i) m(i) = r.record.residuals[i].*flag;
  return out;
}

// The sigma's key: the name and the unit its value is in, as the terminal and the report show
// sigmas: angles in arcsec, lengths in the survey's length unit, terms in their units.
std::string SigmaKey(const eocal::ParameterInfo& info, const std::string& length_unit) {
  const bool angle = info.unit == std::string("deg");
  return std::string(info.name) + "_" + (angle ? "arcsec" : eocal::UnitText(info, length_unit));
}

py::dict SigmaOf(const Result& r, bool reasons) {
  py::dict d;
  if (!r.record.has_sigma) return d;
  const std::string& length = r.record.length_unit;
  for (int k = 0; k < eocal::kNumParameters; ++k) {
    const eocal::ParameterInfo& info = eocal::InfoOfParameter(k);
    const eocal::ParameterSigma& s = r.record.sigma[k];
    const double unit = info.unit == std::string("deg") ? 3600.0 : 1.0;
    const std::string key = SigmaKey(info, length);
    if (reasons) {
      if (!s.value) d[py::str(key)] = s.reason;
    } else {
      d[py::str(key)] = s.value ? py::cast(*s.value * unit) : py::none();
    }
  }
  for (const eocal::TermEstimate& t : r.record.terms) {
    const std::string key = SigmaKey(eocal::InfoOfTerm(t.term), length);
    if (reasons) {
      if (!t.sigma.value) d[py::str(key)] = t.sigma.reason;
    } else {
      d[py::str(key)] = t.sigma.value ? py::cast(*t.sigma.value) : py::none();
    }
  }
  return d;
}

// The names of the covariance's rows: the 7 parameters, then the fitted terms.
std::vector<std::string> ParameterNamesOf(const Result& r) {
  if (!r.record.full_covariance_names.empty()) return r.record.full_covariance_names;
  std::vector<std::string> names;
  for (int k = 0; k < eocal::kNumParameters; ++k) names.push_back(eocal::ParameterName(k));
  return names;
}

// Their units, those of the covariance (and of the JSON): deg for angles, the length unit,
// arcsec for axis terms, ppm for RS.
std::vector<std::string> ParameterUnitsOf(const Result& r) {
  std::vector<std::string> units;
  for (const std::string& name : ParameterNamesOf(r)) {
    int k = 0;
    while (k < eocal::kNumParameters && name != eocal::ParameterName(k)) ++k;
    const eocal::ParameterInfo& info = k < eocal::kNumParameters
                                           ? eocal::InfoOfParameter(k)
                                           : eocal::InfoOfTerm(eocal::FindTerm(name));
    units.push_back(eocal::UnitText(info, r.record.length_unit));
  }
  return units;
}

// Every fitted quantity's covariance (ParameterNamesOf order), or None.
py::object FullCovarianceOf(const Result& r) {
  if (r.record.full_covariance) return py::cast(*r.record.full_covariance);
  return MatrixOrNone(r.record.covariance);
}

py::object FullCorrelationOf(const Result& r) {
  std::optional<Eigen::MatrixXd> c;
  if (r.record.full_covariance)
    c = *r.record.full_covariance;
  else if (r.record.covariance)
    c = Eigen::MatrixXd(*r.record.covariance);
  if (!c) return py::none();
  Eigen::MatrixXd corr = *c;
  for (int a = 0; a < c->rows(); ++a)
    for (int b = 0; b < c->cols(); ++b) {
      const double den = std::sqrt((*c)(a, a) * (*c)(b, b));
      corr(a, b) = den > 0 ? (*c)(a, b) / den : (a == b ? 1.0 : std::nan(""));
    }
  return py::cast(corr);
}

// The run's options and what the analyses around the fit found (cross-validation, term
// selection), as dicts.
void BindResultAnalyses(py::class_<Result>* result) {
  (*result)
      .def_property_readonly(
          "options",
          [](const Result& r) {
            py::dict d;
            for (const auto& [name, value] : r.record.options) d[py::str(name)] = value;
            return d;
          },
          "The run's effective options (name: value as text), as the JSON's \"options\".")
      .def_property_readonly(
          "cross_validation",
          [](const Result& r) -> py::object {
            if (!r.record.cross_validation) return py::none();
            const eocal::CrossValidationResult& cv = *r.record.cross_validation;
            auto errors = [](const eocal::PredictionErrors& e) {
              py::dict d;
              d["rms_arcsec"] = e.rms_arcsec;
              d["p95_arcsec"] = e.p95_arcsec;
              return d;
            };
            py::dict d;
            d["folds"] = cv.folds;
            d["num_groups"] = cv.num_groups;
            d["num_predicted"] = cv.num_predicted;
            d["failed_folds"] = cv.failed_folds;
            d["azimuth"] = errors(cv.azimuth);
            d["elevation"] = errors(cv.elevation);
            d["total"] = errors(cv.total);
            d["fit_total"] = errors(cv.fit_total);
            return d;
          },
          "K-fold cross-validation (cross_validate=K): the pointing errors at held-out "
          "directions (arcsec), as the JSON's \"cross_validation\"; None without it.")
      .def_property_readonly(
          "term_selection",
          [](const Result& r) -> py::object {
            if (!r.record.term_selection) return py::none();
            const eocal::TermSelection& ts = *r.record.term_selection;
            py::list selected, path;
            for (int k : ts.selected) selected.append(eocal::TermName(k));
            for (const eocal::TermSelectionStep& s : ts.path) {
              py::dict d;
              d["action"] = eocal::TermSelectionActionName(s.action);
              d["term"] = s.term >= 0 ? py::object(py::str(eocal::TermName(s.term))) : py::none();
              d["bic"] = s.bic;
              d["abs_t"] = s.t;
              d["sky_rms_arcsec"] = s.sky_rms_arcsec;
              d["reason"] = s.reason;
              path.append(d);
            }
            py::dict d;
            d["selected"] = selected;
            d["path"] = path;
            d["num_observations"] = ts.num_observations;
            return d;
          },
          "The automatic term selection (terms=\"auto\"): the terms chosen and every step; None "
          "without it.");
}

void BindResult(py::module_& m) {
  py::class_<Result> result(m, "Result", R"doc(
A fit: the calibration, sigmas, covariance, residuals and the estimator's summary.

Attributes: calibration, method, sigma (one sigma keyed by name and unit, as the terminal and
report show them: roll_arcsec ... pitch_offset_arcsec, tx_m ... (the length unit), CA_arcsec,
RC_m, RS_ppm; None where undetermined), sigma_reason (the same keys -> why None), covariance and
correlation (every fitted quantity: parameter_names, in parameter_units, or None),
residual_az_deg, residual_el_deg, residual_range (ndarrays), outliers and masked (bool
ndarrays), sky_rms_arcsec, rms_az_deg, rms_el_deg, converged, usable, unusable_reasons,
predicted_pointing_arcsec, length_unit, num_outliers, brief, full (the reports); and Baarda's tests of
the final least-squares fit per observation: w, redundancy, mdb_arcsec (NaN when not tested),
rejected (by data snooping); options, cross_validation and term_selection.)doc");
  BindResultAnalyses(&result);
  result.def_property_readonly("calibration", [](const Result& r) { return r.record.calibration; })
      .def_property_readonly("method", [](const Result& r) { return r.record.method; })
      .def_property_readonly("sigma", [](const Result& r) { return SigmaOf(r, false); })
      .def_property_readonly("sigma_reason", [](const Result& r) { return SigmaOf(r, true); })
      .def_property_readonly("covariance", &FullCovarianceOf,
                             "The covariance of every fitted quantity, rows and columns named by "
                             "parameter_names, in parameter_units (NaN where undetermined).")
      .def_property_readonly("correlation", &FullCorrelationOf,
                             "The correlation matrix of the same quantities.")
      .def_property_readonly("parameter_names", &ParameterNamesOf,
                             "roll, pitch, yaw, tx, ty, tz, pitch_offset, then the fitted terms.")
      .def_property_readonly("parameter_units", &ParameterUnitsOf,
                             "The unit of each of parameter_names in covariance: deg, the length "
                             "unit, arcsec, ppm.")
      .def_property_readonly("length_unit", [](const Result& r) { return r.record.length_unit; })
      .def_property_readonly("unusable_reasons",
                             [](const Result& r) { return r.record.unusable_reasons; })
      .def_property_readonly(
          "predicted_pointing_arcsec",
          [](const Result& r) { return r.record.predicted_pointing_arcsec; },
          "The pointing error to expect (arcsec RMS on the sky): cross-validated when run, else "
          "the calibration's own from its covariance; NaN without either.")
      .def_property_readonly(
          "residual_az_deg",
          [](const Result& r) { return PerResidual(r, [](auto& o) { return o.az_deg; }); })
      .def_property_readonly(
          "residual_el_deg",
          [](const Result& r) { return PerResidual(r, [](auto& o) { return o.el_deg; }); })
      .def_property_readonly(
          "residual_range",
          [](const Result& r) { return PerResidual(r, [](auto& o) { return o.range; }); })
      .def_property_readonly(
          "w", [](const Result& r) { return PerResidual(r, [](auto& o) { return o.w; }); })
      .def_property_readonly(
          "redundancy",
          [](const Result& r) { return PerResidual(r, [](auto& o) { return o.redundancy; }); })
      .def_property_readonly(
          "mdb_arcsec",
          [](const Result& r) { return PerResidual(r, [](auto& o) { return o.mdb_arcsec; }); })
      .def_property_readonly(
          "rejected",
          [](const Result& r) { return Flags(r, &eocal::ObservationResidual::rejected); })
      .def_property_readonly(
          "outliers",
          [](const Result& r) { return Flags(r, &eocal::ObservationResidual::outlier); })
      .def_property_readonly(
          "masked", [](const Result& r) { return Flags(r, &eocal::ObservationResidual::masked); })
      .def_property_readonly("sky_rms_arcsec",
                             [](const Result& r) { return r.record.sky_rms_arcsec; })
      .def_property_readonly("rms_az_deg", [](const Result& r) { return r.record.rms_az_deg; })
      .def_property_readonly("rms_el_deg", [](const Result& r) { return r.record.rms_el_deg; })
      .def_property_readonly("num_observations",
                             [](const Result& r) { return r.record.num_observations; })
      .def_property_readonly(
          "num_outliers",
          [](const Result& r) {
            return r.record.refinement ? r.record.refinement->summary.num_outliers : 0;
          })
      .def_property_readonly("converged",
                             [](const Result& r) {
                               if (r.record.refinement)
                                 return r.record.refinement->summary.converged;
                               if (r.record.paper_flow) return r.record.paper_flow->converged;
                               return true;
                             })
      .def_property_readonly("usable", [](const Result& r) { return r.record.usable; })

      .def_property_readonly("brief", [](const Result& r) { return r.summary.brief; })
      .def_property_readonly("full", [](const Result& r) { return r.summary.full; })
      .def(
          "to_json", [](const Result& r) { return eocal::FormatCalibrationJson(r.record); },
          "The calibration JSON (docs/formats.md), as `eocal calibrate --output` writes it.")
      // Pickled as its JSON and reports (for multiprocessing and dask.distributed workers).
      .def(py::pickle(
          [](const Result& r) {
            return py::make_tuple(eocal::FormatCalibrationJson(r.record), r.summary.brief,
                                  r.summary.full, r.summary.usable, r.summary.seconds);
          },
          [](const py::tuple& t) {
            if (t.size() != 5) throw eocal::Error("not a pickled eocal.Result");
            Result r;
            r.record = eocal::ParseCalibrationJson(t[0].cast<std::string>(), "pickle");
            r.summary.brief = t[1].cast<std::string>();
            r.summary.full = t[2].cast<std::string>();
            r.summary.usable = t[3].cast<bool>();
            r.summary.seconds = t[4].cast<double>();
            r.has_summary = true;
            return r;
          }))
      .def("__repr__", [](const Result& r) {
        return "<eocal.Result " + r.record.method + ", " +
               std::to_string(r.record.num_observations) + " observations, sky RMS " +
               std::to_string(r.record.sky_rms_arcsec) + " arcsec>";
      });
}

// A keyword's Python value as the option table's text (calibrate_options.h), checked against the
// option's kind: eocal.Error naming the keyword for a value of another type.
std::string OptionText(const eocal::CalibrateOption& o, const py::handle v) {
  const bool is_bool = py::isinstance<py::bool_>(v) ||
                       py::str(py::type::of(v).attr("__name__")).cast<std::string>() == "bool_";
  const bool is_int = !is_bool && (py::isinstance<py::int_>(v) || py::hasattr(v, "__index__"));
  const bool is_real =
      !is_bool &&
      (is_int || py::isinstance<py::float_>(v) ||
       (py::hasattr(v, "__float__") && !py::isinstance<py::str>(v) && !PyComplex_Check(v.ptr())));
  auto wrong = [&](const std::string& takes) -> std::string {
    throw eocal::Error("keyword " + o.name + " takes " + takes + ", not " +
                           py::str(py::type::of(v).attr("__name__")).cast<std::string>() + " (" +
                           py::repr(v).cast<std::string>() + ")",
                       "see help(eocal.refine)");
  };
  switch (o.kind) {
    case eocal::OptionKind::kBool:
      if (!is_bool) wrong("True or False");
      return v.cast<bool>() ? "true" : "false";
    case eocal::OptionKind::kInteger:
      if (!is_int) wrong("a whole number");
      return py::str(py::int_(py::reinterpret_borrow<py::object>(v))).cast<std::string>();
    case eocal::OptionKind::kNumber:
      if (!is_real) wrong("a number");
      return py::repr(py::float_(py::reinterpret_borrow<py::object>(v))).cast<std::string>();
    case eocal::OptionKind::kChoice:
    case eocal::OptionKind::kText:
      if (!py::isinstance<py::str>(v))
        wrong(o.choices.empty() ? "a string" : "a string (" + o.choices + ")");
      return v.cast<std::string>();
    case eocal::OptionKind::kList: {
      if (py::isinstance<py::str>(v)) return v.cast<std::string>();  // "CA,NPAE", as the CLI's
      if (!py::isinstance<py::sequence>(v)) wrong("a list of names or a comma-separated string");
      std::vector<std::string> items;
      for (const py::handle item : v) {
        if (!py::isinstance<py::str>(item)) wrong("a list of names (strings)");
        items.push_back(item.cast<std::string>());
      }
      return JoinList(items);
    }
  }
  return "";
}

void BindEstimatorFunctions(py::module_& m) {
  m.def(
      "refine",
      [](const ObservationSet& obs, const py::kwargs& kw) {
        return Run(CalibrateOptionsOf(kw, eocal::Method::kCeres, false), obs);
      },
      R"doc(
refine(obs, *, loss="cauchy", loss_scale_arcsec=0, sigma_arcsec=5, sigma_range_m=0.5,
       use_ranges=True, terms=[], fix=[], initial="closed_form", outlier_threshold=0,
       refit=True, max_iterations=100, evaluation="batched", threads=1, residuals=True,
       cross_validate=0, data_snooping=False, w_test_alpha=0.001, test_power=0.8,
       paper_tolerance_deg=1e-7, paper_max_iterations=10000,
       initial_pitch_offset_deg=0) -> Result

The joint Ceres refinement of rotation, translation and pitch offset (and `terms`: CA, NPAE,
TF, TX, RC, RS) from the closed form, with a robust loss, outlier classification, the refit on
the inliers, covariance and what the data cannot determine. The keywords are the options of
`eocal calibrate`, by the same names, from one table (eocal.options(); docs/formats.md,
"Options"): `terms` and `fix` take a list of names or a comma-separated string; terms="auto"
(or "auto:CA,NPAE,...") chooses the terms (result.term_selection); cross_validate=K is K-fold
cross-validation (result.cross_validation); `fix` takes rotation, translation, tx, ty, tz,
pitch_offset and term names; `initial` also takes an eocal.Calibration; the paper's options act
with initial="paper". `threads=0` is every core, the CLI's default; the default here is 1, as
the library's (Python threads and dask workers run surveys in parallel). The GIL is released
during the solve. Raises eocal.Error for a keyword of the wrong type, an option that takes no
effect, invalid options or data that determine no calibration.)doc",
      py::arg("obs"));
  m.def(
      "calibrate",
      [](const ObservationSet& obs, const py::kwargs& kw) {
        return Run(CalibrateOptionsOf(kw, eocal::Method::kCeres, true), obs);
      },
      R"doc(
calibrate(obs, *, method="ceres", **options) -> Result

Any method, as `eocal calibrate`: method="ceres" is refine(), "svd" the closed form, "paper" the
paper's flow; the other keywords are refine()'s, and one that the method does not use is an
error (eocal.options() lists each option's methods).)doc",
      py::arg("obs"));
  m.def(
      "options",
      [] {
        py::list out;
        for (const eocal::CalibrateOption& o : eocal::CalibrateOptionTable()) {
          py::list methods;
          for (auto [bit, name] :
               {std::pair{eocal::kForCeres, "ceres"}, std::pair{eocal::kForSvd, "svd"},
                std::pair{eocal::kForPaper, "paper"}})
            if (o.methods & bit) methods.append(name);
          py::dict d;
          d["name"] = o.name;
          d["kind"] = eocal::OptionKindName(o.kind);
          d["unit"] = o.unit;
          d["default"] = o.default_value;
          d["methods"] = methods;
          d["help"] = o.help;
          if (o.kind == eocal::OptionKind::kNumber || o.kind == eocal::OptionKind::kInteger)
            d["bounds"] = py::make_tuple(o.min, o.max);
          if (!o.choices.empty()) d["choices"] = o.choices;
          out.append(d);
        }
        return out;
      },
      R"doc(
options() -> list of dict

The option table of calibrate() and refine() (and of `eocal calibrate`'s flags and the batch
manifest's columns): name, kind, unit, default, methods, help, bounds, choices.)doc");
  m.def(
      "closed_form",
      [](const ObservationSet& obs, bool residuals) {
        // Through the option table, as calibrate(obs, method="svd", residuals=...).
        py::dict kw;
        kw["method"] = "svd";
        kw["residuals"] = residuals;
        return Run(CalibrateOptionsOf(kw, eocal::Method::kSvd, true), obs);
      },
      R"doc(
closed_form(obs, *, residuals=True) -> Result

The SVD closed form of the paper (eqs. 2-5) with no pitch offset: `eocal calibrate
--method=svd`.)doc",
      py::arg("obs"), py::kw_only(), py::arg("residuals") = true);
  m.def(
      "paper_flow",
      [](const ObservationSet& obs, double tol, int max_it, double d0, bool residuals) {
        // Through the option table (its bounds too), as calibrate(obs, method="paper", ...).
        py::dict kw;
        kw["method"] = "paper";
        kw["paper_tolerance_deg"] = tol;
        kw["paper_max_iterations"] = max_it;
        kw["initial_pitch_offset_deg"] = d0;
        kw["residuals"] = residuals;
        return Run(CalibrateOptionsOf(kw, eocal::Method::kPaper, true), obs);
      },
      R"doc(
paper_flow(obs, *, paper_tolerance_deg=1e-7, paper_max_iterations=10000,
           initial_pitch_offset_deg=0, residuals=True) -> Result

The paper's flow (steps 1-9): the closed form iterated on the pitch offset: `eocal calibrate
--method=paper`.)doc",
      py::arg("obs"), py::kw_only(), py::arg("paper_tolerance_deg") = 1e-7,
      py::arg("paper_max_iterations") = 10000, py::arg("initial_pitch_offset_deg") = 0.0,
      py::arg("residuals") = true);
}

void BindJson(py::module_& m) {
  m.def(
      "read_calibration",
      [](const std::string& path) {
        Result r;
        const eocal::CalibrationFile file =
            eocal::ReadCalibrationFile(path, eocal::kDefaultMaxInputBytes);
        if (file.south_zero_azimuth)
          throw eocal::Error(path + " is a TPOINT term list in S=0 azimuths",
                             "read it with read_tpoint(path) (its azimuths count from South)");
        r.record = file.record;
        r.summary.brief = "read from " + path;
        r.summary.usable = r.record.usable;
        return r;
      },
      "Reads a calibration JSON (docs/formats.md) or a north_cw TPOINT term list (.mod, `eocal "
      "calibrate --tpoint_output`) into a Result (no summary reports), as `eocal apply` reads "
      "them; locate() and point() take it.",
      py::arg("path"));
  m.def(
      "write_tpoint",
      [](const std::string& path, const Result& r, bool south_zero, const std::string& caption) {
        const std::string text = eocal::FormatTpointTermList(eocal::TermListOfRecord(
            r.record, caption.empty() ? "eocal " + r.record.method + " fit" : caption, south_zero));
        eocal::WriteFileAtomically(path, text);
      },
      "Writes the fit as a TPOINT term list (IA IE AN AW and the axis terms, arcsec, TPOINT's "
      "sigmas; south_zero: TPOINT's S=0 azimuths), as `eocal calibrate --tpoint_output`.",
      py::arg("path"), py::arg("result"), py::kw_only(), py::arg("south_zero") = false,
      py::arg("caption") = "");
  m.def(
      "tpoint_terms",
      [](const Result& r, bool south_zero) {
        py::dict d;
        for (const auto& [name, vs] : eocal::TermListOfRecord(r.record, "", south_zero).terms)
          d[py::str(name)] = py::make_tuple(vs.first, vs.second);
        return d;
      },
      "The fit's TPOINT terms: name -> (value_arcsec, sigma_arcsec), TPOINT's names, signs "
      "(south_zero: S=0) and sigmas, as the term list has them.",
      py::arg("result"), py::kw_only(), py::arg("south_zero") = false);
  m.def(
      "read_tpoint",
      [](const std::string& path) {
        std::ifstream in(path, std::ios::binary);
        if (!in) throw eocal::Error("cannot read " + path, "check the path");
        const std::string text((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
        const eocal::TpointTermList list = eocal::ParseTpointTermList(text, path);
        py::dict terms;
        for (const auto& [name, vs] : list.terms)
          terms[py::str(name)] = py::make_tuple(vs.first, vs.second);
        py::dict d;
        d["caption"] = list.caption;
        d["num_observations"] = list.num_observations;
        d["sky_rms_arcsec"] = list.sky_rms_arcsec;
        d["south_zero"] = list.south_zero;
        d["terms"] = terms;
        return d;
      },
      "Reads a TPOINT term list (.mod): caption, num_observations, sky_rms_arcsec, south_zero "
      "and terms (name -> (value_arcsec, sigma_arcsec)), as written.",
      py::arg("path"));
  m.def(
      "calibration_from_json",
      [](const std::string& text) {
        Result r;
        r.record = eocal::ParseCalibrationJson(text, "JSON text");
        return r;
      },
      "Parses calibration JSON text into a Result.", py::arg("text"));
  m.def(
      "write_calibration",
      [](const std::string& path, const Result& r) {
        eocal::WriteFileAtomically(path, eocal::FormatCalibrationJson(r.record));
      },
      "Writes the result as a calibration JSON, atomically (as `eocal calibrate --output`).",
      py::arg("path"), py::arg("result"));
}

}  // namespace

// The keywords of refine() / calibrate(): the option table's options, by name. `method` is the
// estimator when the function has none of its own (calibrate()).
eocal::CalibrateOptions CalibrateOptionsOf(const py::dict& kw, eocal::Method method,
                                           bool method_keyword) {
  eocal::CalibrateOptions o;
  o.method = method;
  // The library's default of threads: 1 (Python threads and dask workers run surveys in parallel).
  o.refine.num_threads = 1;
  std::vector<std::string> given;
  std::optional<Calibration> initial;
  for (const auto& item : kw) {
    const std::string key = py::str(item.first);
    const eocal::CalibrateOption* option = eocal::FindCalibrateOption(key);
    if (option == nullptr || (key == "method" && !method_keyword))
      throw eocal::Error(std::string(method_keyword ? "calibrate()" : "refine()") +
                             " has no keyword '" + key + "'",
                         key == "method" ? "refine() is the ceres refinement: use "
                                           "eocal.calibrate(obs, method=...) for another method"
                                         : "see help(eocal.refine) for its keywords");
    if (key == "initial" && py::isinstance<Calibration>(item.second)) {
      initial = item.second.cast<Calibration>();
    } else {
      eocal::SetCalibrateOption(key, OptionText(*option, item.second), key, &o);
    }
    given.push_back(key);
  }
  if (initial) {
    o.refine.initial_guess = eocal::InitialGuess::kGiven;
    o.refine.initial_calibration = initial;
  }
  eocal::ReadInitialCalibration(&o);
  if (o.select_terms && eocal::AnyTerm(o.refine.fixed.terms))
    throw eocal::Error("fix lists a term with terms='auto'", "drop the term from fix");
  if (const std::optional<eocal::InertOption> inert = eocal::FindInertOption(o, given))
    throw eocal::Error(
        inert->name + " has no effect with " + inert->because + "='" + inert->because_value + "'" +
            (inert->and_because.empty()
                 ? ""
                 : " and " + inert->and_because + "='" + inert->and_because_value + "'") +
            ": " + inert->reason,
        inert->hint);
  std::string error;
  if (!o.refine.IsValid(&error)) throw eocal::Error("invalid refinement options: " + error);
  return o;
}

namespace {

// The network adjustment (docs/bundle.md): eocal.adjust(), eocal.read_network(), and
// eocal.intersect(), as `eocal adjust` and `eocal apply --network`.
py::dict TargetsOf(const eocal::Network& network, const eocal::NetworkResult& r) {
  const py::ssize_t n = static_cast<py::ssize_t>(r.targets.size());
  py::array_t<double> position({n, py::ssize_t{3}}), shift({n, py::ssize_t{3}});
  py::array_t<double> covariance({n, py::ssize_t{3}, py::ssize_t{3}});
  py::array_t<double> w(n), redundancy(n);
  py::array_t<bool> known(n), mis_surveyed(n);
  py::array_t<int> count(n);
  std::vector<std::string> ids;
  for (py::ssize_t j = 0; j < n; ++j) {
    const eocal::NetworkTargetResult& t = r.targets[j];
    ids.push_back(network.targets[j].id);
    known.mutable_at(j) = network.targets[j].known;
    for (int a = 0; a < 3; ++a) {
      position.mutable_at(j, a) = t.position_in_site[a];
      shift.mutable_at(j, a) = network.targets[j].known ? t.shift[a] : NAN;
      for (int b = 0; b < 3; ++b) covariance.mutable_at(j, a, b) = t.covariance(a, b);
    }
    w.mutable_at(j) = t.w;
    redundancy.mutable_at(j) = t.redundancy;
    mis_surveyed.mutable_at(j) = t.mis_surveyed;
    count.mutable_at(j) = t.num_observations;
  }
  py::dict d;
  d["id"] = ids, d["known"] = known, d["position"] = position, d["covariance"] = covariance;
  d["shift"] = shift, d["w"] = w, d["redundancy"] = redundancy, d["num_observations"] = count;
  d["mis_surveyed"] = mis_surveyed;
  return d;
}

// The readings' residuals, w-tests and verdict, in the observations' order (readings.csv's).
py::dict ReadingsOf(const eocal::NetworkResult& r) {
  const py::ssize_t n = static_cast<py::ssize_t>(r.readings.size());
  py::array_t<double> az(n), el(n), range(n), rms(n), w(n), redundancy(n);
  py::array_t<double> mdb(n), mdb_range(n), bnr(n);
  py::array_t<bool> outlier(n), in_fit(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const eocal::NetworkReadingResidual& x = r.readings[i];
    az.mutable_at(i) = x.masked ? NAN : x.az_arcsec,
    el.mutable_at(i) = x.masked ? NAN : x.el_arcsec;
    range.mutable_at(i) = x.range, rms.mutable_at(i) = x.masked ? NAN : x.whitened_rms;
    w.mutable_at(i) = x.w, redundancy.mutable_at(i) = x.redundancy;
    outlier.mutable_at(i) = x.outlier, in_fit.mutable_at(i) = x.in_fit;
    mdb.mutable_at(i) = x.mdb_arcsec, mdb_range.mutable_at(i) = x.mdb_range;
    bnr.mutable_at(i) = x.bnr;
  }
  py::dict d;
  d["az_residual_arcsec"] = az, d["el_residual_arcsec"] = el;
  d["range_residual_m"] = range, d["whitened_rms"] = rms;
  d["w"] = w, d["redundancy"] = redundancy, d["outlier"] = outlier, d["in_fit"] = in_fit;
  d["mdb_arcsec"] = mdb, d["mdb_range_m"] = mdb_range, d["bnr"] = bnr;
  return d;
}

// The outlier verdict's options as `eocal adjust` takes them: checked by calibrate's option
// table (one rule, one message); refit given with the loss 'none' is an error.
void SetVerdictOptions(double w_test_alpha, double test_power, const py::object& refit,
                       eocal::NetworkOptions* options) {
  eocal::CalibrateOptions table;
  eocal::SetCalibrateOption("w_test_alpha", eocal::CalibrateOptionNumberText(w_test_alpha),
                            "w_test_alpha", &table);
  eocal::SetCalibrateOption("test_power", eocal::CalibrateOptionNumberText(test_power),
                            "test_power", &table);
  options->w_test_alpha = table.refine.w_test_alpha;
  options->test_power = table.refine.test_power;
  if (refit.is_none()) return;
  if (options->loss == eocal::LossType::kNone)
    throw eocal::Error(
        "refit takes no effect with loss='none' (there are no outliers to refit "
        "without)",
        "drop refit, or give a robust loss (loss='cauchy')");
  options->refit_without_outliers = refit.cast<bool>();
}

// One of adjust()'s inputs: a path (str or os.PathLike), or a pandas DataFrame written as the
// CSV it stands for (its columns the file's; NaN an empty cell), named "observations
// (DataFrame)" in messages. *path: the path ("" for a DataFrame).
eocal::NetworkCsv NetworkInput(const py::object& input, const char* what, std::string* path) {
  path->clear();
  if (py::hasattr(input, "to_csv") && !py::isinstance<py::str>(input)) {
    const std::string text = py::str(input.attr("to_csv")(py::arg("index") = false));
    return {std::string(what) + " (DataFrame)", text};
  }
  *path = py::str(py::module_::import("os").attr("fspath")(input)).cast<std::string>();
  return eocal::NetworkCsvFile(*path);
}

// A frame's origin given as (lat, lon, h) or "LAT,LON,H", validated; none for None.
std::optional<eocal::GeodeticPosition> OriginOf(const py::object& origin, const char* what) {
  if (origin.is_none()) return std::nullopt;
  eocal::GeodeticPosition g;
  if (py::isinstance<py::str>(origin)) {
    g = eocal::ParseStation(origin.cast<std::string>());
  } else {
    const std::vector<double> v = origin.cast<std::vector<double>>();
    if (v.size() != 3) throw eocal::Error(std::string(what) + " is (lat_deg, lon_deg, h_m)");
    g = {v[0], v[1], v[2]};
  }
  eocal::ValidateGeodeticPosition(g, what);
  return g;
}

// `eocal calibrate --targets` (shared_targets.h): the readings (a path or a DataFrame) name the
// targets of the targets file; the keywords are calibrate()'s that act with a targets file.
py::dict CalibrateTargets(const py::object& readings_in, const py::object& targets_in,
                          const std::string& azimuth, const py::object& station,
                          const py::kwargs& kw) {
  const eocal::CalibrateOptions options = CalibrateOptionsOf(kw, eocal::Method::kCeres, true);
  std::vector<std::string> given;
  for (const auto& item : kw) given.push_back(py::str(item.first));
  if (const std::optional<eocal::InertOption> inert =
          eocal::FindOptionInertWithTargets(options, given))
    throw eocal::Error(inert->name + " has no effect with targets: " + inert->reason, inert->hint);
  eocal::AzimuthConvention convention;
  if (!eocal::ParseAzimuthConvention(azimuth, &convention))
    throw eocal::Error("invalid azimuth '" + azimuth + "'", "use north_cw or x_ccw");
  std::string readings_path, targets_path;
  eocal::NetworkCsv readings = NetworkInput(readings_in, "readings", &readings_path);
  eocal::NetworkCsv targets = NetworkInput(targets_in, "targets", &targets_path);
  const eocal::Network survey = eocal::ReadSurveyWithTargets(
      std::move(readings), std::move(targets), eocal::SurveyTracker(options, convention),
      OriginOf(station, "station"));
  eocal::SharedTargetsCalibration c;
  {
    py::gil_scoped_release release;
    c = eocal::CalibrateWithTargets(options, survey);
  }
  Result t;
  t.record = c.record;
  t.summary.brief = "one tracker adjusted with its " + std::to_string(survey.targets.size()) +
                    " targets (calibrate --targets)";
  t.summary.usable = t.record.usable;
  t.summary.seconds = c.result.seconds;
  t.has_summary = true;
  py::dict d;
  d["result"] = t;
  d["targets"] = TargetsOf(survey, c.result);
  d["readings"] = ReadingsOf(c.result);
  d["num_outliers"] = c.result.num_outliers;
  d["num_outliers_kept"] = c.result.num_outliers_kept;
  d["num_mis_surveyed"] = c.result.num_mis_surveyed;
  d["warnings"] = c.result.warnings;
  return d;
}

py::dict Adjust(const py::object& observations_in, const py::object& targets_in,
                const py::object& trackers_in, const std::string& loss, int threads,
                const py::object& site, double w_test_alpha, double test_power,
                const py::object& refit, const std::string& report) {
  eocal::NetworkOptions options;
  if (!eocal::ParseLossType(loss, &options.loss))
    throw eocal::Error("invalid loss '" + loss + "'",
                       "use none, huber, cauchy, soft_l1, arctan or tukey");
  SetVerdictOptions(w_test_alpha, test_power, refit, &options);
  options.num_threads = threads > 0 ? threads : eocal::RefineOptions::EveryCore();
  const std::optional<eocal::GeodeticPosition> origin = OriginOf(site, "site");
  std::string observations, targets, trackers;  // the paths given ("" for a DataFrame)
  eocal::NetworkCsv observations_csv = NetworkInput(observations_in, "observations", &observations);
  eocal::NetworkCsv targets_csv = NetworkInput(targets_in, "targets", &targets);
  eocal::NetworkCsv trackers_csv = NetworkInput(trackers_in, "trackers", &trackers);
  eocal::OutputFiles outputs;  // the report never replaces an input
  outputs.AddInput("observations", observations);
  outputs.AddInput("targets", targets);
  outputs.AddInput("trackers", trackers);
  if (!report.empty()) outputs.AddOutput("report", report);
  outputs.Check();
  const eocal::Network network = eocal::ReadNetwork(
      std::move(observations_csv), std::move(targets_csv), std::move(trackers_csv), origin);
  eocal::NetworkResult r;
  {
    py::gil_scoped_release release;
    r = eocal::AdjustNetwork(network, options);
  }
  if (!report.empty()) {
    eocal::NetworkReportOptions o;
    o.observations_path = network.source_name;
    outputs.Stage("report", eocal::RenderNetworkReport(network, r, o));
    outputs.Commit();
  }
  py::dict per_tracker;
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    Result t;
    t.record = eocal::TrackerRecord(network, r, static_cast<int>(k));
    t.summary.brief = "tracker " + network.trackers[k].name + " of a network adjustment";
    t.summary.usable = t.record.usable;
    per_tracker[py::str(network.trackers[k].name)] = t;
  }
  py::dict d;
  d["trackers"] = per_tracker;
  d["targets"] = TargetsOf(network, r);
  d["readings"] = ReadingsOf(r);
  d["w_test_critical_value"] = r.w_test.critical_value;
  d["num_outliers"] = r.num_outliers, d["num_outliers_kept"] = r.num_outliers_kept;
  d["num_mis_surveyed"] = r.num_mis_surveyed;
  d["warnings"] = r.warnings;
  d["usable"] = eocal::NetworkUnusableReasons(r).empty();
  d["tracker_covariance"] = r.tracker_covariance;
  d["tracker_covariance_names"] = eocal::TrackerParameterNames(network.trackers);
  d["variance_factor"] = r.variance_factor;
  d["redundancy"] = r.redundancy;
  d["global_test_accepted"] = r.global_test.accepted;
  d["converged"] = r.converged;
  d["network"] = eocal::NetworkCalibrationOf(network, r);
  return d;
}

py::tuple Intersect(const py::object& network, const std::vector<std::string>& tracker,
                    const std::vector<double>& az_deg, const std::vector<double>& el_deg,
                    const py::object& range_m, const py::object& face) {
  const eocal::NetworkCalibration n =
      py::isinstance<eocal::NetworkCalibration>(network)
          ? network.cast<eocal::NetworkCalibration>()
          : eocal::ReadNetworkCalibration(py::str(network).cast<std::string>());
  std::vector<double> range = range_m.is_none() ? std::vector<double>(az_deg.size(), NAN)
                                                : range_m.cast<std::vector<double>>();
  const std::vector<int> faces =
      face.is_none() ? std::vector<int>(az_deg.size(), 1) : face.cast<std::vector<int>>();
  if (tracker.size() != az_deg.size() || el_deg.size() != az_deg.size() ||
      range.size() != az_deg.size() || faces.size() != az_deg.size())
    throw eocal::Error("tracker, az_deg, el_deg (and range_m, face) need one value per reading");
  std::vector<eocal::NetworkReading> readings;
  for (size_t i = 0; i < tracker.size(); ++i) {
    const int k = n.TrackerIndex(tracker[i]);
    if (k < 0) throw eocal::Error("tracker '" + tracker[i] + "' is not in the network");
    readings.push_back({k, az_deg[i], el_deg[i], range[i], faces[i]});
  }
  const eocal::Intersection x = eocal::IntersectReadings(n, readings);
  return py::make_tuple(Eigen::Vector3d(x.position_in_site), Eigen::Matrix3d(x.covariance));
}

// `eocal simulate --num_trackers`: the site's four files into output_dir, and its truth.
py::dict SimulateSiteInto(const std::string& output_dir, const eocal::SiteSimulationOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw eocal::Error(why);
  if (output_dir.empty()) throw eocal::Error("simulate_site needs output_dir");
  eocal::SimulatedSite site;
  {
    py::gil_scoped_release release;
    site = eocal::SimulateSite(o);
  }
  py::dict truth, paths;
  for (const auto& [name, path] : eocal::WriteSimulatedSite(site, output_dir))
    paths[py::str(name)] = path;
  for (size_t k = 0; k < site.truth.size(); ++k)
    truth[py::str(site.network.trackers[k].name)] = site.truth[k];
  const py::ssize_t n = static_cast<py::ssize_t>(site.true_targets.size());
  py::array_t<double> position({n, py::ssize_t{3}});
  std::vector<std::string> ids;
  for (py::ssize_t j = 0; j < n; ++j) {
    ids.push_back(site.network.targets[j].id);
    for (int a = 0; a < 3; ++a) position.mutable_at(j, a) = site.true_targets[j][a];
  }
  py::dict d;
  d["files"] = paths, d["truth"] = truth, d["target_id"] = ids, d["target_position"] = position;
  d["outlier_lines"] = eocal::OutlierLines(site);
  return d;
}

// simulate_site()'s keywords: the flags', the term flags among them (None: not given).
py::dict SimulateSitePy(const std::string& output_dir, int num_trackers, int num_targets,
                        double known_fraction, double target_sigma_m, double min_range_m,
                        double max_range_m, double min_el_deg, double max_el_deg,
                        double angle_noise_arcsec, double range_noise_m, bool gimbal_ranges,
                        double outlier_fraction, double outlier_size_deg, int sightings,
                        std::optional<double> ca_arcsec, std::optional<double> npae_arcsec,
                        std::optional<double> tf_arcsec, std::optional<double> tx_arcsec,
                        std::optional<double> rc_m, std::optional<double> rs_ppm,
                        std::uint64_t seed) {
  eocal::SiteSimulationOptions o;
  o.num_trackers = num_trackers, o.num_targets = num_targets, o.known_fraction = known_fraction;
  o.target_sigma = target_sigma_m, o.min_range = min_range_m, o.max_range = max_range_m;
  o.min_el_deg = min_el_deg, o.max_el_deg = max_el_deg;
  o.angle_noise_arcsec = angle_noise_arcsec, o.range_noise = range_noise_m;
  o.ranges = gimbal_ranges, o.outlier_fraction = outlier_fraction;
  o.outlier_size_deg = outlier_size_deg, o.sightings = sightings, o.seed = seed;
  const std::optional<double> terms[eocal::kNumTerms] = {ca_arcsec, npae_arcsec, tf_arcsec,
                                                         tx_arcsec, rc_m,        rs_ppm};
  for (int t = 0; t < eocal::kNumTerms; ++t)
    if (terms[t]) o.terms.emplace_back(t, *terms[t]);
  return SimulateSiteInto(output_dir, o);
}

void BindNetwork(py::module_& m) {
  py::class_<eocal::NetworkCalibration>(m, "NetworkCalibration",
                                        "An adjusted network's trackers, calibrations and joint "
                                        "covariance (adjust()['network'], read_network()).")
      .def_property_readonly("trackers",
                             [](const eocal::NetworkCalibration& n) {
                               std::vector<std::string> names;
                               for (const auto& t : n.trackers) names.push_back(t.name);
                               return names;
                             })
      .def_readonly("tracker_covariance", &eocal::NetworkCalibration::tracker_covariance)
      .def_property_readonly(
          "tracker_covariance_names",
          [](const eocal::NetworkCalibration& n) {
            return eocal::TrackerParameterNames(n.trackers);
          },
          "The rows of tracker_covariance: \"T1.roll\", ..., \"T1.CA\" (its terms).");
  m.def("adjust", &Adjust, R"doc(
adjust(observations, targets, trackers, *, loss="cauchy", threads=0, site=None,
       w_test_alpha=0.001, test_power=0.8, refit=None, report="") -> dict

The network adjustment of `eocal adjust` on its three CSV files (paths, or pandas DataFrames with
the files' columns, NaN for an empty cell; docs/bundle.md; site:
(lat, lon, h) or "LAT,LON,H", as --site; w_test_alpha, test_power and refit as the flags,
refit True unless given; report: a path for the site report, as --report):
"trackers" (name -> Result, the calibrate schema), "targets" (arrays: id, known, position N x 3
in the site frame, covariance N x 3 x 3, shift, w, redundancy, mis_surveyed, num_observations),
"readings" (arrays in the observations' order, as readings.csv: az_residual_arcsec,
el_residual_arcsec, range_residual_m, whitened_rms, w, redundancy, outlier, in_fit,
mdb_arcsec, mdb_range_m, bnr),
"tracker_covariance" (7 per tracker, then its terms in the order CA NPAE TF TX RC RS; a
tracker's terms are trackers.csv's `terms`), "tracker_covariance_names" (its rows: "T1.roll",
..., "T1.CA"), "variance_factor", "redundancy", "global_test_accepted",
"w_test_critical_value", "num_outliers", "num_outliers_kept", "num_mis_surveyed", "warnings",
"converged", "usable" and "network" (a NetworkCalibration for intersect()).)doc",
        py::arg("observations"), py::arg("targets"), py::arg("trackers"), py::kw_only(),
        py::arg("loss") = "cauchy", py::arg("threads") = 0, py::arg("site") = py::none(),
        py::arg("w_test_alpha") = 0.001, py::arg("test_power") = 0.8, py::arg("refit") = py::none(),
        py::arg("report") = "");
  m.def("simulate_site", &SimulateSitePy, R"doc(
simulate_site(output_dir, *, num_trackers=3, num_targets=50, known_fraction=1/3,
              target_sigma_m=0, min_range_m=300, max_range_m=5000, min_el_deg=-2, max_el_deg=45,
              angle_noise_arcsec=5, range_noise_m=0.3, gimbal_ranges=True, outlier_fraction=0,
              outlier_size_deg=1, sightings=1, ca_arcsec=None, npae_arcsec=None,
              tf_arcsec=None, tx_arcsec=None, rc_m=None, rs_ppm=None, seed=1) -> dict

`eocal simulate --num_trackers` with its flags' defaults: writes observations.csv, targets.csv,
trackers.csv and truth.json into output_dir (the same bytes). A term given (ca_arcsec ...
rs_ppm, as the flags) is in every tracker's truth and in trackers.csv's terms. Returns
"files" (name ->
path, for adjust()), "truth" (tracker -> Calibration), "target_id", "target_position" (N x 3,
site frame) and "outlier_lines" (the lines of observations.csv with a gross error).)doc",
        py::arg("output_dir"), py::kw_only(), py::arg("num_trackers") = 3,
        py::arg("num_targets") = 50, py::arg("known_fraction") = 1.0 / 3.0,
        py::arg("target_sigma_m") = 0.0, py::arg("min_range_m") = 300.0,
        py::arg("max_range_m") = 5000.0, py::arg("min_el_deg") = -2.0, py::arg("max_el_deg") = 45.0,
        py::arg("angle_noise_arcsec") = 5.0, py::arg("range_noise_m") = 0.3,
        py::arg("gimbal_ranges") = true, py::arg("outlier_fraction") = 0.0,
        py::arg("outlier_size_deg") = 1.0, py::arg("sightings") = 1,
        py::arg("ca_arcsec") = py::none(), py::arg("npae_arcsec") = py::none(),
        py::arg("tf_arcsec") = py::none(), py::arg("tx_arcsec") = py::none(),
        py::arg("rc_m") = py::none(), py::arg("rs_ppm") = py::none(),
        py::arg("seed") = std::uint64_t{1});
  m.def("calibrate_targets", &CalibrateTargets, R"doc(
calibrate_targets(readings, targets, *, azimuth="north_cw", station=None, **options) -> dict

`eocal calibrate --targets`: one tracker's readings (a path or a DataFrame: id, gimbal_az_deg,
gimbal_el_deg, optional gimbal_range_m, weight, face, tracker) of the targets of a targets file
(a path or a DataFrame: id, e_m, n_m, u_m or lat_deg, lon_deg, h_m with station, sigma_m or
sigma_h_m and sigma_v_m), repeated sightings of a target sharing one position, adjusted with the
tracker (docs/bundle.md, "One tracker, shared targets"). The keywords are calibrate()'s that act
here: loss, loss_scale_arcsec, sigma_arcsec, sigma_range_m, use_ranges, refit, max_iterations,
threads, residuals, w_test_alpha, test_power and terms (CA NPAE TF TX RC RS); another is an
error. Returns "result" (a Result, method
"network", as the calibration JSON), "targets" and "readings" (arrays, as adjust()'s),
"num_outliers", "num_outliers_kept", "num_mis_surveyed" and "warnings".)doc",
        py::arg("readings"), py::arg("targets"), py::kw_only(), py::arg("azimuth") = "north_cw",
        py::arg("station") = py::none());
  m.def("read_network", &eocal::ReadNetworkCalibration,
        "The NetworkCalibration of a network.json (`eocal adjust`).", py::arg("path"));
  m.def("intersect", &Intersect, R"doc(
intersect(network, tracker, az_deg, el_deg, range_m=None, face=None) -> (position 3,
covariance 3 x 3)

One target located from its readings by the network's trackers (names, degrees, length unit),
as `eocal apply --network`: the site-frame position and its covariance (the readings' noise and
the trackers' calibrations). `network`: a NetworkCalibration or the path of a network.json.)doc",
        py::arg("network"), py::arg("tracker"), py::arg("az_deg"), py::arg("el_deg"),
        py::arg("range_m") = py::none(), py::arg("face") = py::none());
}

}  // namespace

void BindGeometry(py::module_& m);

void BindEstimators(py::module_& m) {
  BindResult(m);
  BindEstimatorFunctions(m);
  BindJson(m);
  BindGeometry(m);
  BindNetwork(m);
}
