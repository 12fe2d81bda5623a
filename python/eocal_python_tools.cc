// The `eocal` Python module: survey planning, batches and the drift report, as `eocal plan` and
// `eocal batch` run them.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "eocal/eocal.h"

namespace py = pybind11;

eocal::CalibrateOptions CalibrateOptionsOf(const py::dict& kw, eocal::Method method,
                                           bool method_keyword);

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Candidates: a targets CSV (as `eocal plan --candidates`), or an N x 3 array of positions in
// the local frame (directions=True: unit directions, stars).
std::vector<eocal::PlanTarget> CandidatesOf(const py::object& candidates, bool directions,
                                            eocal::AzimuthConvention convention) {
  if (py::isinstance<py::str>(candidates))
    return eocal::ReadPlanTargets(candidates.cast<std::string>(), convention);
  const Array a = Array::ensure(candidates);
  if (!a || a.ndim() != 2 || a.shape(1) != 3)
    throw eocal::Error("candidates must be a targets CSV path or an N x 3 array (east, north, up)");
  std::vector<eocal::PlanTarget> out;
  auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < v.shape(0); ++i) {
    eocal::PlanTarget t;
    t.id = "C" + std::to_string(i + 1);
    t.target_in_local = Eigen::Vector3d(v(i, 0), v(i, 1), v(i, 2));
    if (!t.target_in_local.allFinite() || t.target_in_local.norm() == 0.0)
      throw eocal::Error("candidates[" + std::to_string(i) + "] is not a finite, non-zero vector");
    t.is_direction = directions;
    if (directions) t.target_in_local.normalize();
    out.push_back(t);
  }
  return out;
}

py::dict PlanDict(const eocal::PlanResult& p, const std::vector<int>& selected) {
  py::dict sigma, reasons;
  for (const eocal::PredictedSigma& s : p.sigmas) {
    const std::string key = s.name + "_" + s.unit;
    if (s.sigma.value) {
      sigma[py::str(key)] = *s.sigma.value;
    } else {
      sigma[py::str(key)] = py::none();
      reasons[py::str(key)] = s.sigma.reason;
    }
  }
  py::array_t<double> map({static_cast<py::ssize_t>(p.map.size()), py::ssize_t{5}});
  auto m = map.mutable_unchecked<2>();
  for (size_t i = 0; i < p.map.size(); ++i) {
    const eocal::PointingPrediction& q = p.map[i];
    m(i, 0) = q.az_deg, m(i, 1) = q.el_deg, m(i, 2) = q.sigma_az_arcsec;
    m(i, 3) = q.sigma_el_arcsec, m(i, 4) = q.sigma_arcsec;
  }
  py::dict d;
  d["selected"] = selected;
  d["num_targets"] = p.num_targets;
  d["determined"] = p.determined();
  d["undetermined"] = p.undetermined;
  d["sigma"] = sigma;
  d["sigma_reason"] = reasons;
  d["worst_pointing_arcsec"] = p.worst_pointing_arcsec;
  d["rms_pointing_arcsec"] = p.rms_pointing_arcsec;
  d["map"] = map;
  return d;
}

py::dict Plan(const py::object& candidates, int select, double sigma_arcsec, double sigma_range_m,
              bool use_ranges, const std::string& terms, const std::string& criterion,
              double map_range_m, bool directions, const std::string& azimuth,
              const std::string& report, const std::string& length_unit) {
  eocal::PlanOptions o;
  o.sigmas.angle_arcsec = sigma_arcsec;
  o.sigmas.range = sigma_range_m;
  o.sigmas.use_ranges = use_ranges;
  std::string error;
  if (!eocal::ParseTermList(terms, &o.terms, &error))
    throw eocal::Error("invalid terms: " + error, "terms: " + eocal::TermNamesText());
  if (!eocal::ParseDesignCriterion(criterion, &o.criterion))
    throw eocal::Error("invalid criterion '" + criterion + "'", "use worst_pointing or d_optimal");
  if (!eocal::ParseAzimuthConvention(azimuth, &o.nominal.convention))
    throw eocal::Error("invalid azimuth '" + azimuth + "'", "use north_cw or x_ccw");
  o.map_range = map_range_m;
  eocal::CheckLengthUnit(length_unit);
  o.length_unit = length_unit;
  if (!o.IsValid(&error)) throw eocal::Error("invalid plan options: " + error);
  const std::vector<eocal::PlanTarget> all =
      CandidatesOf(candidates, directions, o.nominal.convention);
  if (select < 0 || select > static_cast<int>(all.size()))
    throw eocal::Error("select must be in [0, " + std::to_string(all.size()) + "] (0: all)");
  std::vector<int> chosen;
  eocal::PlanResult result;
  {
    py::gil_scoped_release release;
    if (select > 0) chosen = eocal::SelectTargets(all, select, o);
    std::vector<eocal::PlanTarget> used;
    for (int i : chosen) used.push_back(all[i]);
    result = eocal::PredictSurvey(select > 0 ? used : all, o);
  }
  if (!report.empty())
    eocal::WriteFileAtomically(report, eocal::RenderPlanReport(result, all, chosen, o));
  return PlanDict(result, chosen);
}

// A batch's summary: its rows as dicts, the CSV and JSON `eocal batch` writes, the drift report.
py::list RowsOf(const eocal::BatchSummary& s) {
  py::list rows;
  for (const eocal::BatchRow& r : s.rows) {
    py::dict d;
    d["name"] = r.name, d["label"] = r.label, d["observations"] = r.observations_path;
    d["output"] = r.output_path, d["status"] = eocal::BatchStatusName(r.status);
    d["error"] = r.error, d["reason"] = r.reason, d["method"] = r.method;
    d["num_observations"] = r.num_observations, d["num_outliers"] = r.num_outliers;
    d["converged"] = r.converged, d["usable"] = r.usable;
    d["sky_rms_arcsec"] = r.sky_rms_arcsec, d["seconds"] = r.seconds;
    py::dict parameters;
    for (int k = 0; k < eocal::kNumParameters; ++k)
      parameters[eocal::InfoOfParameter(k).json_key] = r.parameters[k];
    d["parameters"] = parameters;
    rows.append(d);
  }
  return rows;
}

eocal::DriftOptions DriftOptionsOf(double alpha, double flag_sigmas) {
  eocal::DriftOptions o;
  if (!(alpha > 0.0 && alpha < 1.0)) throw eocal::Error("alpha must be in (0, 1)");
  if (!(flag_sigmas >= 0.0)) throw eocal::Error("flag_sigmas must be >= 0 (0: family-wise)");
  o.alpha = alpha;
  o.flag_sigmas = flag_sigmas;
  return o;
}

py::dict DriftDict(const eocal::BatchSummary& s, double alpha, double flag_sigmas) {
  const eocal::DriftAnalysis a = eocal::AnalyzeDrift(s, DriftOptionsOf(alpha, flag_sigmas));
  py::list flags, trends, failed;
  for (const eocal::DriftFlag& f : a.flags) {
    py::dict d;
    d["parameter"] = f.parameter, d["from"] = f.from, d["to"] = f.to, d["unit"] = f.unit;
    d["difference"] = f.difference, d["combined_sigma"] = f.combined_sigma, d["ratio"] = f.ratio;
    flags.append(d);
  }
  for (const eocal::DriftTrend& t : a.trends) {
    py::dict d;
    d["parameter"] = t.parameter, d["unit"] = t.unit, d["mean"] = t.mean;
    d["num_calibrations"] = t.num_calibrations, d["rate_per_day"] = t.rate_per_day;
    d["rate_sigma"] = t.rate_sigma, d["reduced_chi_square"] = t.reduced_chi_square;
    trends.append(d);
  }
  for (const eocal::BatchRow* r : a.failed) failed.append(r->name);
  py::dict d;
  d["flags"] = flags, d["trends"] = trends, d["failed"] = failed;
  d["num_tests"] = a.num_tests, d["critical_value"] = a.critical_value;
  return d;
}

eocal::BatchSummary Batch(const py::object& surveys, const std::string& output_dir,
                          const std::string& manifest, bool force, bool reports, int threads,
                          const std::string& azimuth, const py::kwargs& kw) {
  eocal::BatchSurvey defaults;
  if (!eocal::ParseAzimuthConvention(azimuth, &defaults.read.convention))
    throw eocal::Error("invalid azimuth '" + azimuth + "'", "use north_cw or x_ccw");
  defaults.calibrate = CalibrateOptionsOf(kw, eocal::Method::kCeres, true);
  const std::vector<std::string> paths =
      surveys.is_none() ? std::vector<std::string>() : surveys.cast<std::vector<std::string>>();
  if (manifest.empty() == paths.empty())
    throw eocal::Error(paths.empty() ? "no surveys: give a manifest or observation files"
                                     : "both a manifest and observation files given",
                       "batch(['a.csv', 'b.csv'], 'out'), or batch(None, 'out', manifest='m.csv')");
  const std::vector<eocal::BatchSurvey> list = manifest.empty()
                                                   ? eocal::BatchSurveysOfFiles(paths, defaults)
                                                   : eocal::ReadBatchManifest(manifest, defaults);
  eocal::BatchOptions o;
  o.output_dir = output_dir;
  o.force = force;
  o.write_reports = reports;
  o.num_threads = threads;
  eocal::BatchSummary summary;
  py::gil_scoped_release release;
  eocal::RunBatch(o, list, &summary);
  return summary;
}

}  // namespace

void BindTools(py::module_& m) {
  m.def("plan", &Plan, R"doc(
plan(candidates, *, select=0, sigma_arcsec=5, sigma_range_m=0.5, use_ranges=True, terms="",
     criterion="worst_pointing", map_range_m=0, directions=False, azimuth="north_cw",
     report="", length_unit="m") -> dict

`eocal plan`: the predicted sigmas and pointing-error map of a survey of `candidates` (a targets
CSV path, or an N x 3 array of local positions; directions=True: unit directions), or of the best
`select` of them. Returns selected (indices), sigma (name_unit -> one sigma, None when not
determined), sigma_reason, undetermined, worst_pointing_arcsec, rms_pointing_arcsec and map
(rows az_deg, el_deg, sigma_az_arcsec, sigma_el_arcsec, sigma_arcsec); report=PATH writes the
HTML report.)doc",
        py::arg("candidates"), py::kw_only(), py::arg("select") = 0, py::arg("sigma_arcsec") = 5.0,
        py::arg("sigma_range_m") = 0.5, py::arg("use_ranges") = true, py::arg("terms") = "",
        py::arg("criterion") = "worst_pointing", py::arg("map_range_m") = 0.0,
        py::arg("directions") = false, py::arg("azimuth") = "north_cw", py::arg("report") = "",
        py::arg("length_unit") = "m");
  py::class_<eocal::BatchSummary>(m, "BatchSummary", R"doc(
The summary of batch(): rows (one dict per survey: name, label, status, error, usable,
parameters, ...), num_calibrated, num_up_to_date, num_failed, csv() and json() (the files `eocal
batch` writes), drift_report(alpha=0.05, flag_sigmas=0) (the HTML drift report) and drift()
(the same analysis as a dict).)doc")
      .def_property_readonly("rows", &RowsOf)
      .def_readonly("num_calibrated", &eocal::BatchSummary::num_calibrated)
      .def_readonly("num_up_to_date", &eocal::BatchSummary::num_up_to_date)
      .def_readonly("num_failed", &eocal::BatchSummary::num_failed)
      .def("csv", &eocal::FormatBatchSummaryCsv)
      .def("json", &eocal::FormatBatchSummaryJson)
      .def(
          "drift_report",
          [](const eocal::BatchSummary& s, double alpha, double flag_sigmas) {
            return eocal::RenderDriftReport(s, DriftOptionsOf(alpha, flag_sigmas));
          },
          py::kw_only(), py::arg("alpha") = 0.05, py::arg("flag_sigmas") = 0.0)
      .def("drift", &DriftDict, py::kw_only(), py::arg("alpha") = 0.05,
           py::arg("flag_sigmas") = 0.0,
           "The drift analysis: flags (steps beyond the trend, most significant first: "
           "parameter, from, to, difference, combined_sigma, ratio, unit), trends (parameter, "
           "rate_per_day, rate_sigma, unit, ...), num_tests, critical_value, failed (names).");
  m.def("batch", &Batch, R"doc(
batch(surveys, output_dir, *, manifest="", force=False, reports=False, threads=1,
      azimuth="north_cw", **options) -> BatchSummary

`eocal batch`: calibrates observation files (or a manifest's surveys) into output_dir (created
when missing), NAME.json each, skipping those up to date; options are calibrate()'s keywords.
A survey that fails is its row (status "failed", error), not an exception.)doc",
        py::arg("surveys"), py::arg("output_dir"), py::kw_only(), py::arg("manifest") = "",
        py::arg("force") = false, py::arg("reports") = false, py::arg("threads") = 1,
        py::arg("azimuth") = "north_cw");
}
