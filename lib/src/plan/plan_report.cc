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

namespace {

const char* kColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b",
                         "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#d62728"};

// Where the map is: at targets at the map range, or at directions (targets at infinity).
std::string MapPlace(const PlanOptions& options) {
  if (options.map_range > 0) {
    char text[96];
    std::snprintf(text, sizeof(text), "at targets %g %s away", options.map_range,
                  options.length_unit.c_str());
    return text;
  }
  return "at directions: targets at infinity (no sensor offset effect; give a map range for "
         "targets at a finite range)";
}

void WritePointingMap(const PlanResult& plan, const PlanOptions& options, std::ostringstream& h) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "worst %.3f arcsec, RMS %.3f arcsec", plan.worst_pointing_arcsec,
                plan.rms_pointing_arcsec);
  h << "<h2>Predicted pointing error of the calibrated tracker</h2>\n<p>One sigma on the sky "
       "from the calibration's uncertainty (a reading's own noise not included), "
    << XmlEscape(MapPlace(options)) << ": " << buf << ".</p>\n";
  std::map<double, SvgSeries> by_el;
  for (const PointingPrediction& p : plan.map) {
    SvgSeries& s = by_el[std::round(p.el_deg * 1e6) / 1e6];
    s.x.push_back(p.az_deg);
    s.y.push_back(p.sigma_arcsec);
  }
  std::vector<SvgSeries> series;
  for (auto& [el, s] : by_el) {
    char name[32];
    std::snprintf(name, sizeof(name), "elevation %g deg", el);
    s.name = name;
    s.line = true;
    s.color = kColors[series.size() % 10];
    series.push_back(s);
  }
  SvgPlotOptions po =
      SvgAxes("predicted pointing error", "azimuth (deg)", "sigma on the sky (arcsec)");
  po.width = 760;
  po.height = 360;
  po.ymin = 0;
  po.legend_width = 130;
  h << RenderSvgPlot(series, po) << "\n";
}

// The candidates and the selected targets: on the sky (azimuth, elevation) and by range, the
// selected ones as larger red squares over the grey candidates.
void WriteTargets(const std::vector<PlanTarget>& candidates, const std::vector<int>& selected,
                  const PlanOptions& options, std::ostringstream& h) {
  SvgSeries all, chosen, all_range, chosen_range;
  all.name = "candidate (" + std::to_string(candidates.size()) + ")";
  all.color = "#999", all.marker_size = 2.5;
  chosen.name = "selected (" + std::to_string(selected.size()) + ")";
  chosen.color = "#d62728", chosen.marker = "square", chosen.marker_size = 4;
  std::vector<bool> is_selected(candidates.size(), false);
  for (int i : selected) is_selected[i] = true;
  bool any_range = false;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const PlanTarget& t = candidates[i];
    const AzEl ae = AzElFromVector(t.target_in_local, options.nominal.convention);
    SvgSeries& sky = is_selected[i] ? chosen : all;
    sky.x.push_back(ae.az_deg), sky.y.push_back(ae.el_deg);
    if (t.is_direction) continue;
    any_range = true;
    SvgSeries& by_range = is_selected[i] ? chosen_range : all_range;
    by_range.x.push_back(ae.az_deg), by_range.y.push_back(t.target_in_local.norm());
  }
  all_range.name = all.name, all_range.color = all.color, all_range.marker_size = 2.5;
  chosen_range.name = chosen.name, chosen_range.color = chosen.color;
  chosen_range.marker = "square", chosen_range.marker_size = 4;
  SvgPlotOptions po = SvgAxes("targets on the sky", "azimuth (deg)", "elevation (deg)", 0, 360);
  po.width = 760, po.height = 320, po.legend_width = 130;
  h << "<h2>Targets</h2>\n<p>Candidates in grey, the selected targets as red squares; targets "
       "at several ranges in one direction overlap on the sky: the second plot separates them "
       "by range.</p>\n"
    << RenderSvgPlot({all, chosen}, po) << "\n";
  if (!any_range) return;
  SvgPlotOptions pr =
      SvgAxes("targets by range", "azimuth (deg)", "range (" + options.length_unit + ")", 0, 360);
  pr.width = 760, pr.height = 280, pr.legend_width = 130, pr.log_y = true;
  h << RenderSvgPlot({all_range, chosen_range}, pr) << "\n";
}

}  // namespace

std::string RenderPlanReport(const PlanResult& plan, const std::vector<PlanTarget>& candidates,
                             const std::vector<int>& selected, const PlanOptions& options,
                             const std::string& title) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << XmlEscape(title)
    << "</title><style>body{font-family:sans-serif;margin:2em}td,th{padding:2px 8px;"
       "text-align:right}</style></head><body>\n<h1>"
    << XmlEscape(title) << "</h1>\n<p>" << plan.num_targets << " targets"
    << (selected.empty() ? "" : " selected of " + std::to_string(candidates.size()) + " candidates")
    << "; angle sigma " << options.sigmas.angle_arcsec << " arcsec"
    << (options.sigmas.use_ranges ? ", laser ranges" : ", no laser ranges") << "; "
    << (plan.determined() ? "every parameter is determined" : "NOT every parameter is determined")
    << ".</p>\n<h2>Predicted standard deviations (Cram&eacute;r-Rao bound)</h2>\n<table>"
       "<tr><th>parameter</th><th>sigma</th><th>unit</th></tr>\n";
  for (const PredictedSigma& s : plan.sigmas) {
    char v[64] = "not determined";
    if (s.sigma.value) std::snprintf(v, sizeof(v), "%.4g", *s.DisplaySigma());
    h << "<tr><td>" << XmlEscape(s.name) << "</td><td>" << v << "</td><td>"
      << XmlEscape(s.DisplayUnit(options.length_unit)) << "</td></tr>\n";
  }
  h << "</table>\n";
  for (const std::string& u : plan.undetermined)
    h << "<p>undetermined: " << XmlEscape(u) << "</p>\n";
  if (plan.determined()) WritePointingMap(plan, options, h);
  WriteTargets(candidates, selected, options, h);
  h << "</body></html>\n";
  return h.str();
}

}  // namespace eocal
