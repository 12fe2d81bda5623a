// The `eocal` Python module: results, the estimators, simulation, localisation and guidance, the
// calibration JSON (eocal_python.cc has the module, observations and calibrations).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "eocal/eocal.h"

namespace py = pybind11;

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

py::dict SigmaOf(const Result& r, bool reasons) {
  py::dict d;
  if (!r.record.has_sigma) return d;
  for (int k = 0; k < eocal::kNumParameters; ++k) {
    const eocal::ParameterSigma& s = r.record.sigma[k];
    if (reasons) {
      if (!s.value) d[eocal::ParameterName(k)] = s.reason;
    } else {
      d[eocal::ParameterName(k)] = s.value ? py::cast(*s.value) : py::none();
    }
  }
  for (const eocal::TermEstimate& t : r.record.terms) {
    if (reasons) {
      if (!t.sigma.value) d[t.name()] = t.sigma.reason;
    } else {
      d[t.name()] = t.sigma.value ? py::cast(*t.sigma.value) : py::none();
    }
  }
  return d;
}

void BindResult(py::module_& m) {
  py::class_<Result>(m, "Result", R"doc(
A fit: the calibration, sigmas, covariance, residuals and the estimator's summary.

Attributes: calibration, method, sigma (name -> one sigma in the parameter's unit, deg for
angles, or None), sigma_reason (name -> why None), covariance and correlation (7 x 7 ndarrays in
the order roll, pitch, yaw, tx, ty, tz, pitch_offset, or None), residual_az_deg, residual_el_deg,
residual_range (ndarrays), outliers and masked (bool ndarrays), sky_rms_arcsec, rms_az_deg,
rms_el_deg, converged, usable, num_outliers, brief, full (the reports); and Baarda's tests of
the final least-squares fit per observation: w, redundancy, mdb_arcsec (NaN when not tested),
rejected (by data snooping).)doc")
      .def_property_readonly("calibration", [](const Result& r) { return r.record.calibration; })
      .def_property_readonly("method", [](const Result& r) { return r.record.method; })
      .def_property_readonly("sigma", [](const Result& r) { return SigmaOf(r, false); })
      .def_property_readonly("sigma_reason", [](const Result& r) { return SigmaOf(r, true); })
      .def_property_readonly("covariance",
                             [](const Result& r) { return MatrixOrNone(r.record.covariance); })
      .def_property_readonly("correlation",
                             [](const Result& r) {
                               if (!r.record.refinement) return py::object(py::none());
                               return MatrixOrNone(r.record.refinement->correlation);
                             })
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
      .def_property_readonly("num_outliers",
                             [](const Result& r) {
                               return r.record.refinement ? r.record.refinement->num_outliers : 0;
                             })
      .def_property_readonly("converged",
                             [](const Result& r) {
                               if (r.record.refinement) return r.record.refinement->converged;
                               if (r.record.paper_flow) return r.record.paper_flow->converged;
                               return true;
                             })
      .def_property_readonly("usable", [](const Result& r) { return r.summary.usable; })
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

eocal::CalibrateOptions RefineOptionsOf(const py::dict& kw) {
  eocal::CalibrateOptions o;
  o.method = eocal::Method::kCeres;
  eocal::RefineOptions& ro = o.refine;
  std::string error;
  for (const auto& item : kw) {
    const std::string key = py::str(item.first);
    const py::handle v = item.second;
    if (key == "loss") {
      if (!eocal::ParseLossType(v.cast<std::string>(), &ro.loss))
        throw eocal::Error("invalid loss '" + v.cast<std::string>() + "'",
                           "use one of " + eocal::LossTypeNamesText());
    } else if (key == "loss_scale_arcsec") {
      ro.loss_scale_arcsec = v.cast<double>();
    } else if (key == "sigma_arcsec") {
      ro.sigma_arcsec = v.cast<double>();
    } else if (key == "sigma_range_m") {
      ro.sigma_range = v.cast<double>();
    } else if (key == "use_ranges") {
      ro.use_ranges = v.cast<bool>();
    } else if (key == "outlier_threshold") {
      ro.outlier_threshold = v.cast<double>();
    } else if (key == "refit") {
      ro.refit_without_outliers = v.cast<bool>();
    } else if (key == "max_iterations") {
      ro.max_iterations = v.cast<int>();
    } else if (key == "evaluation") {
      const std::string e = v.cast<std::string>();
      if (e == "batched")
        ro.evaluation = eocal::RefineOptions::Evaluation::kBatched;
      else if (e == "autodiff")
        ro.evaluation = eocal::RefineOptions::Evaluation::kAutoDiffPerObservation;
      else
        throw eocal::Error("invalid evaluation '" + e + "'", "use 'batched' or 'autodiff'");
    } else if (key == "data_snooping") {
      ro.data_snooping = v.cast<bool>();
    } else if (key == "w_test_alpha") {
      ro.w_test_alpha = v.cast<double>();
    } else if (key == "test_power") {
      ro.test_power = v.cast<double>();
    } else if (key == "threads") {
      // As the CLI's --threads: 0 is every core.
      ro.num_threads = v.cast<int>();
      if (ro.num_threads < 0 || ro.num_threads > eocal::RefineOptions::kMaxThreads)
        throw eocal::Error("threads must be in [0, " +
                           std::to_string(eocal::RefineOptions::kMaxThreads) + "] (0: every core)");
      if (ro.num_threads == 0) ro.num_threads = eocal::RefineOptions::EveryCore();
    } else if (key == "residuals") {
      o.include_residuals = v.cast<bool>();
    } else if (key == "terms") {
      if (!eocal::ParseTermList(JoinList(v.cast<std::vector<std::string>>()), &ro.terms, &error))
        throw eocal::Error("invalid terms: " + error, "terms: " + eocal::TermNamesText());
    } else if (key == "fix") {
      if (!ro.fixed.Parse(JoinList(v.cast<std::vector<std::string>>()), &error))
        throw eocal::Error("invalid fix: " + error, "fixable: " + eocal::FixableNamesText());
    } else if (key == "initial") {
      if (py::isinstance<py::str>(v)) {
        const std::string s = v.cast<std::string>();
        if (s == "closed_form")
          ro.initial_guess = eocal::InitialGuess::kClosedForm;
        else if (s == "paper")
          ro.initial_guess = eocal::InitialGuess::kClosedFormThenPaper;
        else
          throw eocal::Error("invalid initial '" + s + "'",
                             "use 'closed_form', 'paper' or an eocal.Calibration");
      } else {
        ro.initial_guess = eocal::InitialGuess::kGiven;
        ro.initial_calibration = v.cast<Calibration>();
      }
    } else {
      throw eocal::Error("refine() has no keyword '" + key + "'",
                         "see help(eocal.refine) for its keywords");
    }
  }
  if (!ro.use_ranges && kw.contains("sigma_range_m"))
    throw eocal::Error("sigma_range_m has no effect with use_ranges=False: the fit uses no range",
                       "drop one of the keywords");
  if (ro.loss == eocal::LossType::kNone)
    for (const char* key : {"loss_scale_arcsec", "refit"})
      if (kw.contains(key))
        throw eocal::Error(std::string(key) +
                               " has no effect with loss='none': it belongs to a "
                               "robust loss",
                           "drop it, or choose a robust loss");
  if (!ro.IsValid(&error)) throw eocal::Error("invalid refinement options: " + error);
  return o;
}

eocal::CalibrateOptions PaperOptionsOf(eocal::Method method, double tolerance, int max_iterations,
                                       double initial_pitch_offset_deg, bool residuals) {
  eocal::CalibrateOptions o;
  o.method = method;
  o.include_residuals = residuals;
  o.refine.paper_flow.tolerance_deg = tolerance;
  o.refine.paper_flow.max_iterations = max_iterations;
  o.refine.paper_flow.initial_pitch_offset_deg = initial_pitch_offset_deg;
  return o;
}

void BindEstimatorFunctions(py::module_& m) {
  m.def(
      "refine",
      [](const ObservationSet& obs, const py::kwargs& kw) { return Run(RefineOptionsOf(kw), obs); },
      R"doc(
refine(obs, *, loss="cauchy", loss_scale_arcsec=0, sigma_arcsec=5, sigma_range_m=0.5,
       use_ranges=True, terms=[], fix=[], initial="closed_form", outlier_threshold=4,
       refit=True, max_iterations=100, evaluation="batched", data_snooping=False,
       w_test_alpha=0.001, test_power=0.8, threads=1, residuals=True) -> Result

The joint Ceres refinement of rotation, translation and pitch offset (and `terms`: CA, NPAE,
TF, TX, RC, RS) from the closed form, with a robust loss, outlier classification, the refit on
the inliers, covariance and what the data cannot determine. The keywords are the flags of
`eocal calibrate` (docs/refinement.md); `fix` takes rotation, translation, tx, ty, tz,
pitch_offset and term names; `initial` also takes an eocal.Calibration. `threads=0` is every
core, the CLI's default; the default here is 1, as the library's (Python threads and dask
workers run surveys in parallel). The GIL is released during the solve. Raises eocal.Error for invalid options or data that determine no calibration.)doc",
      py::arg("obs"));
  m.def(
      "closed_form",
      [](const ObservationSet& obs, bool residuals) {
        return Run(PaperOptionsOf(eocal::Method::kSvd, 1e-7, 10000, 0.0, residuals), obs);
      },
      R"doc(
closed_form(obs, *, residuals=True) -> Result

The SVD closed form of the paper (eqs. 2-5) with no pitch offset: `eocal calibrate
--method=svd`.)doc",
      py::arg("obs"), py::kw_only(), py::arg("residuals") = true);
  m.def(
      "paper_flow",
      [](const ObservationSet& obs, double tol, int max_it, double d0, bool residuals) {
        return Run(PaperOptionsOf(eocal::Method::kPaper, tol, max_it, d0, residuals), obs);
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
        r.record = eocal::ReadCalibrationJson(path);
        r.summary.brief = "read from " + path;
        return r;
      },
      "Reads a calibration JSON (docs/formats.md) into a Result (no summary reports).",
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

void BindGeometry(py::module_& m);

void BindEstimators(py::module_& m) {
  BindResult(m);
  BindEstimatorFunctions(m);
  BindJson(m);
  BindGeometry(m);
}
