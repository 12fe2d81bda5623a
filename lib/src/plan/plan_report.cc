// The plan's HTML report: the predicted pointing error over the sky and the targets (plan.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>

#include "eocal/angles.h"
#include "eocal/plan.h"
#include "report/svg_plot.h"

namespace eocal {

std::string RenderPlanReport(const PlanResult& plan, const std::vector<PlanTarget>& candidates,
                             const std::vector<int>& selected, const PlanOptions& options,
                             const std::string& title) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << XmlEscape(title)
    << "</title><style>body{font-family:sans-serif;margin:2em}td,th{padding:2px 8px;"
       "text-align:right}</style></head><body>\n<h1>"
    << XmlEscape(title) << "</h1>\n<p>" << plan.num_targets << " targets; angle sigma "
    << options.sigmas.angle_arcsec << " arcsec"
    << (options.sigmas.use_ranges ? ", laser ranges" : ", no laser ranges") << "; "
    << (plan.determined() ? "every parameter is determined" : "NOT every parameter is determined")
    << ".</p>\n<h2>Predicted standard deviations (Cram&eacute;r-Rao bound)</h2>\n<table>"
       "<tr><th>parameter</th><th>sigma</th><th>unit</th></tr>\n";
  for (const PredictedSigma& s : plan.sigmas) {
    char v[64] = "not determined";
    if (s.sigma.value) {
      const bool deg = s.unit == std::string("deg");
      std::snprintf(v, sizeof(v), "%.4g", *s.sigma.value * (deg ? 3600 : 1));
    }
    const std::string unit = s.unit == std::string("deg")      ? "arcsec"
                             : s.unit == std::string("length") ? "length unit"
                                                               : s.unit;
    h << "<tr><td>" << XmlEscape(s.name) << "</td><td>" << v << "</td><td>" << unit
      << "</td></tr>\n";
  }
  h << "</table>\n";
  for (const std::string& u : plan.undetermined)
    h << "<p>undetermined: " << XmlEscape(u) << "</p>\n";
  if (plan.determined()) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "worst %.3f arcsec, RMS %.3f arcsec",
                  plan.worst_pointing_arcsec, plan.rms_pointing_arcsec);
    h << "<h2>Predicted pointing error of the calibrated tracker</h2>\n<p>One sigma on the sky "
         "from the calibration's uncertainty (a reading's own noise not included), "
      << (options.map_range > 0 ? "at targets at the map range" : "at directions") << ": " << buf
      << ".</p>\n";
    std::map<double, SvgSeries> by_el;
    const char* colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                            "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#d62728"};
    for (const PointingPrediction& p : plan.map) {
      SvgSeries& s = by_el[std::round(p.el_deg * 1e6) / 1e6];
      s.x.push_back(p.az_deg);
      s.y.push_back(p.sigma_arcsec);
    }
    std::vector<SvgSeries> series;
    for (auto& [el, s] : by_el) {
      char name[32];
      std::snprintf(name, sizeof(name), "el %g", el);
      s.name = name;
      s.line = true;
      s.color = colors[series.size() % 10];
      series.push_back(s);
    }
    SvgPlotOptions po =
        SvgAxes("predicted pointing error", "azimuth (deg)", "sigma on the sky (arcsec)");
    po.width = 640;
    po.height = 360;
    po.ymin = 0;
    h << RenderSvgPlot(series, po) << "\n";
  }
  SvgSeries all;
  all.name = selected.empty() ? "candidates" : "candidates (selected in red)";
  for (const PlanTarget& t : candidates) {
    const AzEl ae = AzElFromVector(t.target_in_local, options.nominal.convention);
    all.x.push_back(ae.az_deg);
    all.y.push_back(ae.el_deg);
  }
  all.highlight.assign(candidates.size(), false);
  for (int i : selected) all.highlight[i] = true;
  SvgPlotOptions po = SvgAxes("targets on the sky", "azimuth (deg)", "elevation (deg)");
  po.width = 640;
  po.height = 320;
  h << "<h2>Targets</h2>\n" << RenderSvgPlot({all}, po) << "\n</body></html>\n";
  return h.str();
}

}  // namespace eocal
