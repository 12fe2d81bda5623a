// The drift of a calibration series: steps between consecutive labelled calibrations, and the
// HTML report with one plot per parameter (batch.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "batch/batch_internal.h"
#include "eocal/batch.h"
#include "report/svg_plot.h"

namespace eocal {
namespace {

// A quantity plotted against time: one of the 7 parameters or a term, in its display unit.
struct Quantity {
  std::string name, unit;
  double scale = 1.0;  // value in the display unit = scale x value in the parameter's unit
  int parameter = -1;  // ParameterIndex, or
  int term = -1;       // Term
};

std::vector<Quantity> QuantitiesOf(const std::vector<const BatchRow*>& rows) {
  std::vector<Quantity> out;
  for (int k = 0; k < kNumParameters; ++k) {
    const ParameterInfo& info = InfoOfParameter(k);
    const bool angle = info.kind != ParameterKind::kTranslation;
    out.push_back({info.name, angle ? "arcsec" : "length unit", angle ? 3600.0 : 1.0, k, -1});
  }
  for (int t = 0; t < kNumTerms; ++t) {
    const bool fitted = std::any_of(rows.begin(), rows.end(), [&](const BatchRow* r) {
      return FindTermEstimate(r->terms, t) != nullptr;
    });
    if (fitted) out.push_back({TermName(t), InfoOfTerm(t).unit, 1.0, -1, t});
  }
  return out;
}

// The value and sigma (parameter's unit) of `q` in `row`; false when the row has no value.
bool ValueOf(const Quantity& q, const BatchRow& row, double* value, std::optional<double>* sigma) {
  if (q.parameter >= 0) {
    *value = row.parameters[q.parameter];
    *sigma = row.sigma[q.parameter].value;
    return true;
  }
  const TermEstimate* e = FindTermEstimate(row.terms, q.term);
  if (e == nullptr) return false;
  *value = e->value;
  *sigma = e->sigma.value;
  return true;
}

// The successful, labelled rows in time order; *days (when not null) receives each one's label
// as days since 1970 (each label parsed once).
std::vector<const BatchRow*> Series(const BatchSummary& summary,
                                    std::vector<double>* days = nullptr) {
  std::vector<std::pair<double, const BatchRow*>> dated;
  for (const BatchRow& r : summary.rows)
    if (r.status != BatchStatus::kFailed && !r.label.empty())
      dated.emplace_back(internal::DaysOfLabel(r.label), &r);
  std::stable_sort(dated.begin(), dated.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<const BatchRow*> rows;
  if (days) days->clear();
  for (const auto& [d, r] : dated) {
    rows.push_back(r);
    if (days) days->push_back(d);
  }
  return rows;
}

std::string Fixed(double v, const char* format = "%.4g") {
  char buf[48];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

std::vector<DriftFlag> FindDrift(const BatchSummary& summary, const DriftOptions& options) {
  const std::vector<const BatchRow*> rows = Series(summary);
  std::vector<DriftFlag> flags;
  for (const Quantity& q : QuantitiesOf(rows)) {
    const BatchRow* previous = nullptr;
    double pv = 0.0;
    std::optional<double> ps;
    for (const BatchRow* r : rows) {
      double v = 0.0;
      std::optional<double> s;
      if (!ValueOf(q, *r, &v, &s)) continue;
      if (previous != nullptr && s && ps) {
        const double combined = std::hypot(*s, *ps);
        if (std::abs(v - pv) > options.flag_sigmas * combined)
          flags.push_back({q.name, previous->label, r->label, v - pv, combined});
      }
      previous = r, pv = v, ps = s;
    }
  }
  return flags;
}

std::string RenderDriftReport(const BatchSummary& summary, const DriftOptions& options) {
  std::vector<double> days;
  const std::vector<const BatchRow*> rows = Series(summary, &days);
  const std::vector<DriftFlag> flags = FindDrift(summary, options);
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << XmlEscape(options.title)
       << "</title><style>body{font-family:sans-serif;margin:2em}td,th{padding:2px 8px;"
          "text-align:right}.flag{color:#d62728}svg{margin:4px}</style></head><body>\n<h1>"
       << XmlEscape(options.title) << "</h1>\n<p>" << rows.size() << " labelled calibrations, from "
       << (rows.empty() ? "-" : XmlEscape(rows.front()->label)) << " to "
       << (rows.empty() ? "-" : XmlEscape(rows.back()->label))
       << ". Bars are one sigma; a red point differs from the previous calibration by more than "
       << Fixed(options.flag_sigmas, "%g") << " combined sigmas (sqrt(s1^2 + s2^2)).</p>\n";
  html << "<h2>Steps beyond " << Fixed(options.flag_sigmas, "%g") << " sigma (" << flags.size()
       << ")</h2>\n<table><tr><th>parameter</th><th>from</th><th>to</th><th>difference</th>"
          "<th>combined sigma</th><th>ratio</th></tr>\n";
  for (const DriftFlag& f : flags)
    html << "<tr class=\"flag\"><td>" << XmlEscape(f.parameter) << "</td><td>" << XmlEscape(f.from)
         << "</td><td>" << XmlEscape(f.to) << "</td><td>" << Fixed(f.difference) << "</td><td>"
         << Fixed(f.combined_sigma) << "</td><td>"
         << Fixed(std::abs(f.difference) / f.combined_sigma, "%.1f") << "</td></tr>\n";
  html << "</table>\n<h2>Parameters against time</h2>\n<p>Time in days from "
       << (rows.empty() ? "-" : XmlEscape(rows.front()->label))
       << "; each parameter about its mean, angles in arcsec, translations in the survey's "
          "length unit.</p>\n";
  const double t0 = rows.empty() ? 0.0 : days.front();
  for (const Quantity& q : QuantitiesOf(rows)) {
    SvgSeries series;
    for (size_t j = 0; j < rows.size(); ++j) {
      const BatchRow* r = rows[j];
      double v = 0.0;
      std::optional<double> s;
      if (!ValueOf(q, *r, &v, &s)) continue;
      series.x.push_back(days[j] - t0);
      series.y.push_back(v * q.scale);
      series.y_error.push_back(s ? *s * q.scale : std::nan(""));
      const bool flagged = std::any_of(flags.begin(), flags.end(), [&](const DriftFlag& f) {
        return f.parameter == q.name && f.to == r->label;
      });
      series.highlight.push_back(flagged);
    }
    series.line = true;
    // Plotted about the series' mean (the mean in the title), so that the ticks show the drift.
    double mean = 0.0;
    for (double y : series.y) mean += y / static_cast<double>(series.y.size());
    for (double& y : series.y) y -= mean;
    const std::string title =
        q.name + " (mean " + Fixed(mean / q.scale, "%.10g") + " " +
        (q.parameter >= 0 ? InfoOfParameter(q.parameter).unit : InfoOfTerm(q.term).unit) + ")";
    html << RenderSvgPlot({series}, SvgAxes(title, "days", q.name + " - mean (" + q.unit + ")"))
         << "\n";
  }
  html << "</body></html>\n";
  return html.str();
}

}  // namespace eocal
