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
#include "eocal/statistics.h"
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
    out.push_back({info.name, angle ? "arcsec" : UnitText(info, "m"), angle ? 3600.0 : 1.0, k, -1});
  }
  for (int t : internal::TermsOfRows(rows)) {
    const bool fitted = std::any_of(rows.begin(), rows.end(), [&](const BatchRow* r) {
      return FindTermEstimate(r->terms, t) != nullptr;
    });
    if (fitted) out.push_back({TermName(t), UnitText(InfoOfTerm(t), "m"), 1.0, -1, t});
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

// One quantity's points with a sigma, in the display unit, in time order.
struct Points {
  std::vector<double> t, v, s;
  std::vector<const BatchRow*> rows;
};

Points PointsOf(const Quantity& q, const std::vector<const BatchRow*>& rows,
                const std::vector<double>& days) {
  Points p;
  for (size_t j = 0; j < rows.size(); ++j) {
    double v = 0.0;
    std::optional<double> s;
    if (!ValueOf(q, *rows[j], &v, &s) || !s || !(*s > 0.0)) continue;
    p.t.push_back(days[j]), p.v.push_back(v * q.scale), p.s.push_back(*s * q.scale);
    p.rows.push_back(rows[j]);
  }
  return p;
}

// The weighted least-squares trend through the points (weights 1 / s^2): one rate, and a level
// of its own for each segment between the jumps (jump[i]: a level shift between points i - 1 and
// i), so that a real jump neither bends the trend nor makes the steps around it look drifted.
struct SegmentedTrend {
  DriftTrend trend;
  std::vector<double> segment_mean_t, segment_mean_v;  // per point: its segment's means
};

SegmentedTrend TrendOf(const Quantity& q, const Points& p, const std::vector<bool>& jump) {
  SegmentedTrend out;
  DriftTrend& tr = out.trend;
  tr.parameter = q.name, tr.unit = q.unit;
  const size_t n = p.t.size();
  tr.num_calibrations = static_cast<int>(n);
  if (n == 0) return out;
  out.segment_mean_t.assign(n, 0.0), out.segment_mean_v.assign(n, 0.0);
  double sw_all = 0.0, sv_all = 0.0;
  int segments = 0;
  for (size_t begin = 0; begin < n;) {
    size_t end = begin + 1;
    while (end < n && !jump[end]) ++end;
    double sw = 0.0, st = 0.0, sv = 0.0;
    for (size_t i = begin; i < end; ++i) {
      const double w = 1.0 / (p.s[i] * p.s[i]);
      sw += w, st += w * p.t[i], sv += w * p.v[i];
    }
    for (size_t i = begin; i < end; ++i)
      out.segment_mean_t[i] = st / sw, out.segment_mean_v[i] = sv / sw;
    sw_all += sw, sv_all += sv, ++segments;
    begin = end;
  }
  tr.mean = sv_all / sw_all;
  double stt = 0.0, stv = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double w = 1.0 / (p.s[i] * p.s[i]);
    const double dt = p.t[i] - out.segment_mean_t[i], dv = p.v[i] - out.segment_mean_v[i];
    stt += w * dt * dt, stv += w * dt * dv;
  }
  if (!(stt > 0.0)) return out;
  tr.rate_per_day = stv / stt;
  tr.rate_sigma = 1.0 / std::sqrt(stt);
  double chi2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double r =
        (p.v[i] - out.segment_mean_v[i] - tr.rate_per_day * (p.t[i] - out.segment_mean_t[i])) /
        p.s[i];
    chi2 += r * r;
  }
  const int dof = static_cast<int>(n) - segments - 1;
  if (dof > 0) tr.reduced_chi_square = chi2 / dof;
  return out;
}

// The steps of one quantity beyond `rate` (display unit per day).
std::vector<DriftFlag> StepsOf(const Quantity& q, const Points& p, double rate) {
  std::vector<DriftFlag> steps;
  for (size_t i = 1; i < p.t.size(); ++i) {
    DriftFlag f;
    f.parameter = q.name, f.unit = q.unit;
    f.from = p.rows[i - 1]->label, f.to = p.rows[i]->label;
    f.difference = (p.v[i] - p.v[i - 1]) - rate * (p.t[i] - p.t[i - 1]);
    f.combined_sigma = std::hypot(p.s[i], p.s[i - 1]);
    f.ratio = std::abs(f.difference) / f.combined_sigma;
    steps.push_back(f);
  }
  return steps;
}

}  // namespace

namespace {

// One quantity's series and what the analysis found in it: its points, its segmented trend and
// which points end a flagged step (a jump: where a new segment starts).
struct QuantityDrift {
  Quantity quantity;
  Points points;
  SegmentedTrend fit;
  std::vector<bool> jump;
};

// The analysis, and the per-quantity fits the report plots (computed once for both).
struct DriftComputation {
  std::vector<const BatchRow*> rows;
  std::vector<double> days;
  std::vector<QuantityDrift> quantities;
  DriftAnalysis analysis;
};

// The trend of `d` and its jumps together: a flagged step becomes a level shift of the trend,
// until the flags are stable (a few rounds). Returns the steps of the last round.
std::vector<DriftFlag> FitTrendAndJumps(double critical_value, QuantityDrift* d) {
  const Points& p = d->points;
  d->jump.assign(p.t.size(), false);
  std::vector<DriftFlag> steps;
  for (int round = 0; round < 5; ++round) {
    d->fit = TrendOf(d->quantity, p, d->jump);
    const double rate = std::isfinite(d->fit.trend.rate_sigma) ? d->fit.trend.rate_per_day : 0.0;
    steps = StepsOf(d->quantity, p, rate);
    std::vector<bool> next(p.t.size(), false);
    for (size_t i = 0; i < steps.size(); ++i) next[i + 1] = steps[i].ratio > critical_value;
    if (next == d->jump) break;
    d->jump = next;
  }
  return steps;
}

DriftComputation ComputeDrift(const BatchSummary& summary, const DriftOptions& options) {
  DriftComputation c;
  c.rows = Series(summary, &c.days);
  DriftAnalysis& a = c.analysis;
  for (const BatchRow& r : summary.rows)
    if (r.status == BatchStatus::kFailed) a.failed.push_back(&r);
  for (const Quantity& q : QuantitiesOf(c.rows)) {
    c.quantities.push_back({q, PointsOf(q, c.rows, c.days), {}, {}});
    a.num_tests += std::max(0, static_cast<int>(c.quantities.back().points.t.size()) - 1);
  }
  a.critical_value =
      options.flag_sigmas > 0.0
          ? options.flag_sigmas
          : WTestCriticalValue(options.alpha, std::max(1, a.num_tests), 0.8).critical_value;
  for (QuantityDrift& d : c.quantities) {
    const std::vector<DriftFlag> steps = FitTrendAndJumps(a.critical_value, &d);
    a.trends.push_back(d.fit.trend);
    for (const DriftFlag& f : steps)
      if (f.ratio > a.critical_value) a.flags.push_back(f);
  }
  std::stable_sort(a.flags.begin(), a.flags.end(),
                   [](const DriftFlag& x, const DriftFlag& y) { return x.ratio > y.ratio; });
  return c;
}

}  // namespace

DriftAnalysis AnalyzeDrift(const BatchSummary& summary, const DriftOptions& options) {
  return ComputeDrift(summary, options).analysis;
}

std::vector<DriftFlag> FindDrift(const BatchSummary& summary, const DriftOptions& options) {
  return AnalyzeDrift(summary, options).flags;
}

namespace {

void WriteDriftTables(const DriftAnalysis& a, const DriftOptions& options,
                      std::ostringstream& html) {
  if (!a.failed.empty()) {
    html << "<h2>Failed surveys (" << a.failed.size() << ", left out)</h2>\n<ul>\n";
    for (const BatchRow* r : a.failed)
      html << "<li class=\"flag\">" << XmlEscape(r->name)
           << (r->label.empty() ? "" : " (" + XmlEscape(r->label) + ")") << ": "
           << XmlEscape(r->error) << "</li>\n";
    html << "</ul>\n";
  }
  html << "<h2>Steps beyond the trend (" << a.flags.size() << " of " << a.num_tests
       << " tested)</h2>\n<p>A step is the change between consecutive calibrations minus the "
          "trend's over the interval, in combined sigmas sqrt(s1^2 + s2^2); flagged beyond "
       << Fixed(a.critical_value, "%.3g") << " sigma: "
       << (options.flag_sigmas > 0.0
               ? std::string("the fixed threshold (--drift_sigmas)")
               : "the family-wise critical value at alpha " + Fixed(options.alpha, "%g") +
                     " over the " + std::to_string(a.num_tests) + " steps (Sidak)")
       << ". Most significant first.</p>\n<table><tr><th>parameter</th><th>from</th><th>to</th>"
          "<th>step beyond trend</th><th>combined sigma</th><th>ratio</th></tr>\n";
  for (const DriftFlag& f : a.flags)
    html << "<tr class=\"flag\"><td>" << XmlEscape(f.parameter) << "</td><td>" << XmlEscape(f.from)
         << "</td><td>" << XmlEscape(f.to) << "</td><td>" << Fixed(f.difference) << " " << f.unit
         << "</td><td>" << Fixed(f.combined_sigma) << " " << f.unit << "</td><td>"
         << Fixed(f.ratio, "%.1f") << "</td></tr>\n";
  html << "</table>\n<h2>Trends</h2>\n<table><tr><th>parameter</th><th>calibrations</th>"
          "<th>rate per day</th><th>sigma</th><th>rate / sigma</th><th>reduced chi^2 about the "
          "trend</th></tr>\n";
  for (const DriftTrend& t : a.trends) {
    const bool fitted = std::isfinite(t.rate_sigma);
    const bool significant = fitted && std::abs(t.rate_per_day) > 3.0 * t.rate_sigma;
    html << "<tr" << (significant ? " class=\"flag\"" : "") << "><td>" << XmlEscape(t.parameter)
         << "</td><td>" << t.num_calibrations << "</td><td>"
         << (fitted ? Fixed(t.rate_per_day) + " " + t.unit + "/day" : std::string("-"))
         << "</td><td>" << (fitted ? Fixed(t.rate_sigma) : std::string("-")) << "</td><td>"
         << (fitted ? Fixed(t.rate_per_day / t.rate_sigma, "%.1f") : std::string("-"))
         << "</td><td>"
         << (std::isfinite(t.reduced_chi_square) ? Fixed(t.reduced_chi_square, "%.3g")
                                                 : std::string("-"))
         << "</td></tr>\n";
  }
  html << "</table>\n";
}

// One quantity's plot: its points about the weighted mean with one-sigma bars, those that end a
// flagged step in red, and its trend as a dashed line per segment (the fit's own segments).
std::string DriftPlot(const QuantityDrift& d, double t0) {
  const Quantity& q = d.quantity;
  const Points& p = d.points;
  const DriftTrend& trend = d.fit.trend;
  SvgSeries series;
  for (size_t i = 0; i < p.t.size(); ++i) {
    series.x.push_back(p.t[i] - t0);
    series.y.push_back(p.v[i] - trend.mean);
    series.y_error.push_back(p.s[i]);
    series.highlight.push_back(d.jump[i]);
  }
  series.line = true;
  std::vector<SvgSeries> plotted = {series};
  if (std::isfinite(trend.rate_sigma)) {
    for (size_t begin = 0; begin < p.t.size();) {
      size_t end = begin + 1;
      while (end < p.t.size() && !d.jump[end]) ++end;
      SvgSeries line;
      for (size_t i : {begin, end - 1}) {
        line.x.push_back(p.t[i] - t0);
        line.y.push_back(d.fit.segment_mean_v[i] - trend.mean +
                         trend.rate_per_day * (p.t[i] - d.fit.segment_mean_t[i]));
      }
      line.line = true, line.markers = false, line.dashed = true, line.color = "#555";
      plotted.push_back(line);
      begin = end;
    }
  }
  const bool angle = q.unit == "arcsec" && q.parameter >= 0;
  const std::string title = q.name + " (mean " +
                            (angle ? Fixed(trend.mean / 3600.0, "%.7f") + " deg"
                                   : Fixed(trend.mean, "%.6g") + " " + q.unit) +
                            ")";
  return RenderSvgPlot(plotted, SvgAxes(title, "days", q.name + " - mean (" + q.unit + ")"));
}

}  // namespace

std::string RenderDriftReport(const BatchSummary& summary, const DriftOptions& options) {
  const DriftComputation c = ComputeDrift(summary, options);
  const std::vector<const BatchRow*>& rows = c.rows;
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << XmlEscape(options.title)
       << "</title><style>body{font-family:sans-serif;margin:2em}td,th{padding:2px 8px;"
          "text-align:right;border-bottom:1px solid #eee}.flag{color:#d62728}svg{margin:4px}"
          ".grid{display:flex;flex-wrap:wrap}</style></head><body>\n<h1>"
       << XmlEscape(options.title) << "</h1>\n<p>" << rows.size() << " labelled calibrations, from "
       << (rows.empty() ? "-" : XmlEscape(rows.front()->label)) << " to "
       << (rows.empty() ? "-" : XmlEscape(rows.back()->label))
       << ". Values of angles in deg; their steps, sigmas and rates in arcsec; lengths in the "
          "survey's length unit.</p>\n";
  WriteDriftTables(c.analysis, options, html);
  html << "<h2>Parameters against time</h2>\n<p>Days from "
       << (rows.empty() ? "-" : XmlEscape(rows.front()->label))
       << "; each quantity about its weighted mean, with one-sigma bars, its trend (dashed) and "
          "the calibrations that end a flagged step in red.</p>\n<div class=\"grid\">\n";
  const double t0 = rows.empty() ? 0.0 : c.days.front();
  for (const QuantityDrift& d : c.quantities) html << DriftPlot(d, t0) << "\n";
  html << "</div>\n</body></html>\n";
  return html.str();
}

}  // namespace eocal
