#include "eocal/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "eocal/residuals.h"
#include "eocal/version.h"
#include "svg_plot.h"

namespace eocal {
namespace {

std::string Escape(const std::string& s) { return XmlEscape(s); }

std::string Num(double v, const char* fmt = "%.6g") {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

struct Point {
  double x, y;
  bool highlight;
};

SvgSeries SeriesOf(const std::vector<Point>& points) {
  SvgSeries series;
  for (const Point& p : points) {
    series.x.push_back(p.x);
    series.y.push_back(p.y);
    series.highlight.push_back(p.highlight);
  }
  return series;
}

// A scatter (or line) plot of points (svg_plot.h).
std::string Plot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                 const std::vector<Point>& points, bool line, bool log_y, double xmin,
                 double xmax) {
  SvgSeries series = SeriesOf(points);
  series.line = line;
  SvgPlotOptions options = SvgAxes(title, xlabel, ylabel, xmin, xmax);
  options.log_y = log_y;
  return RenderSvgPlot({series}, options);
}

// A residual scatter plot: every inlier (decimated beyond SvgPlotOptions::max_points), every
// outlier in red (at the edge when beyond the inliers' scale), and the binned mean of the inliers
// as an orange line.
std::string ResidualPlot(const std::string& title, const std::string& xlabel,
                         const std::string& ylabel, const std::vector<Point>& points, double xmin,
                         double xmax) {
  const SvgSeries scatter = SeriesOf(points);
  double lo = 1e300, hi = -1e300;
  constexpr int kBins = 18;
  std::vector<double> sum(kBins, 0.0);
  std::vector<int> count(kBins, 0);
  for (const Point& p : points) {
    if (p.highlight || !std::isfinite(p.y)) continue;
    lo = std::min(lo, p.y), hi = std::max(hi, p.y);
    const int b = std::clamp(static_cast<int>((p.x - xmin) / (xmax - xmin) * kBins), 0, kBins - 1);
    sum[b] += p.y;
    ++count[b];
  }
  SvgSeries mean;
  mean.name = "binned mean";
  mean.color = "#ff7f0e";
  mean.line = true;
  mean.markers = false;
  for (int b = 0; b < kBins; ++b) {
    if (count[b] == 0) continue;
    mean.x.push_back(xmin + (b + 0.5) * (xmax - xmin) / kBins);
    mean.y.push_back(sum[b] / count[b]);
  }
  SvgPlotOptions options = SvgAxes(title, xlabel, ylabel, xmin, xmax);
  if (lo <= hi) {  // scaled to the inliers; outliers beyond are drawn at the edge
    const double pad = 0.08 * std::max(hi - lo, 1e-9);
    options.ymin = lo - pad;
    options.ymax = hi + pad;
  }
  return RenderSvgPlot({scatter, mean}, options);
}

// Polar sky plot: azimuth clockwise from North at the top, zenith at the centre, the horizon
// (and below) at the rim; each observation an arrow of its residual (scaled), outliers in red.
std::string SkyPlot(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                    AzimuthConvention convention) {
  const double size = 460, c = size / 2, radius = 190;
  double min_el = 0.0;
  for (const Observation& o : set.observations)
    min_el = std::min(min_el, AzElFromVector(o.target_in_local, convention).el_deg);
  min_el = std::floor(min_el / 10.0) * 10.0;
  std::vector<double> mags;
  for (const ObservationResidual& r : res)
    if (!r.outlier) mags.push_back(std::hypot(r.az_deg, r.el_deg));
  std::sort(mags.begin(), mags.end());
  const double typical = mags.empty() ? 0.0 : mags[mags.size() * 9 / 10];
  // Scale: the 90th-percentile inlier residual becomes 25 px.
  const double scale = typical > 0 ? 25.0 / typical : 0.0;
  auto pos = [&](double az_deg, double el_deg, double* x, double* y) {
    const double rr = radius * (90.0 - el_deg) / (90.0 - min_el);
    // Screen azimuth: north_cw clockwise from the top; x_ccw counter-clockwise from the right.
    const double a = DegToRad(az_deg);
    if (convention == AzimuthConvention::kNorthClockwise) {
      *x = c + rr * std::sin(a), *y = c - rr * std::cos(a);
    } else {
      *x = c + rr * std::cos(a), *y = c - rr * std::sin(a);
    }
  };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << size << "\" height=\"" << size
    << "\" viewBox=\"0 0 " << size << " " << size << "\" class=\"plot\">";
  s << "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"5\" "
       "markerHeight=\"5\" orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" "
       "fill=\"#1f77b4\"/></marker></defs>";
  for (double el = 90.0 - 30.0; el >= min_el - 1e-9; el -= 30.0) {
    const double rr = radius * (90.0 - el) / (90.0 - min_el);
    s << "<circle cx=\"" << c << "\" cy=\"" << c << "\" r=\"" << rr
      << "\" fill=\"none\" stroke=\"#ddd\"/>";
    s << "<text x=\"" << c + 3 << "\" y=\"" << c - rr - 2 << "\" class=\"small\">" << Num(el, "%g")
      << "&#176;</text>";
  }
  s << "<circle cx=\"" << c << "\" cy=\"" << c << "\" r=\"" << radius
    << "\" fill=\"none\" stroke=\"#888\"/>";
  const char* labels_ncw[4] = {"N", "E", "S", "W"};
  for (int k = 0; k < 4; ++k) {
    double x, y;
    pos(90.0 * k, min_el - 6.0 * (90.0 - min_el) / radius * 3, &x, &y);
    s << "<text x=\"" << x << "\" y=\"" << y + 4 << "\" text-anchor=\"middle\">"
      << (convention == AzimuthConvention::kNorthClockwise ? labels_ncw[k] : Num(90.0 * k, "%g"))
      << "</text>";
  }
  // At most about 2000 inlier arrows; every outlier is drawn.
  const size_t step = std::max<size_t>(1, res.size() / 2000);
  for (size_t i = 0; i < res.size(); ++i) {
    if (res[i].masked || (i % step != 0 && !res[i].outlier)) continue;
    const AzEl ref = AzElFromVector(set.observations[i].target_in_local, convention);
    double x, y;
    pos(ref.az_deg, ref.el_deg, &x, &y);
    if (res[i].outlier) {
      s << "<circle cx=\"" << x << "\" cy=\"" << y
        << "\" r=\"4\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"1.5\"/>";
      continue;
    }
    // The residual as a tangent-plane vector: azimuth component times cos(el), elevation component.
    const double da = res[i].az_deg * std::cos(DegToRad(ref.el_deg)) * scale;
    const double de = res[i].el_deg * scale;
    const double a = DegToRad(ref.az_deg);
    double ex, ey;  // screen directions of increasing azimuth and elevation
    if (convention == AzimuthConvention::kNorthClockwise) {
      ex = std::cos(a) * da - std::sin(a) * de;
      ey = std::sin(a) * da + std::cos(a) * de;
    } else {
      ex = -std::sin(a) * da - std::cos(a) * de;
      ey = -std::cos(a) * da + std::sin(a) * de;
    }
    s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"1.5\" fill=\"#1f77b4\"/>";
    s << "<line x1=\"" << x << "\" y1=\"" << y << "\" x2=\"" << x + ex << "\" y2=\"" << y + ey
      << "\" stroke=\"#1f77b4\" marker-end=\"url(#arrow)\"/>";
  }
  s << "<text x=\"8\" y=\"" << size - 8
    << "\" class=\"small\">arrow of 25 px = " << Num(typical * 3600, "%.3g")
    << " arcsec (90th percentile of the inliers); red circles: outliers</text>";
  s << "</svg>";
  return s.str();
}

// The fitted axis and range terms: value, sigma and t-statistic, each in the term's unit.
std::string TermsTable(const std::vector<TermEstimate>& terms) {
  if (terms.empty()) return "";
  std::ostringstream h;
  h << "<h2 id=\"terms\">Terms</h2>\n<table><tr><th>term</th><th>value</th><th>sigma</th>"
       "<th>unit</th><th>t</th></tr>";
  for (const TermEstimate& t : terms) {
    h << "<tr><td class=\"l\">" << t.name() << "</td><td>" << Num(t.value, "%.4f") << "</td><td>"
      << (t.sigma.value ? Num(*t.sigma.value, "%.4f")
                        : "<span class=\"warn\">" + Escape(t.sigma.reason) + "</span>")
      << "</td><td>" << t.unit() << "</td><td>"
      << (t.t_statistic() ? Num(*t.t_statistic(), "%.1f") : std::string("&#8211;")) << "</td></tr>";
  }
  h << "</table>\n";
  return h.str();
}

void WriteHead(const CalibrationRecord& record, const ReportOptions& options,
               std::ostringstream& h) {
  const AzimuthConvention conv = record.calibration.convention;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/><title>"
    << Escape(options.title)
    << "</title><style>"
       "body{font-family:sans-serif;margin:24px;color:#222;max-width:1400px}"
       "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:4px "
       "10px;text-align:right}"
       "th{background:#f4f4f4}td.l,th.l{text-align:left}.warn{color:#a33}"
       "svg.plot{margin:6px;border:1px solid #eee;font-size:11px}svg "
       "text.title{font-size:13px;font-weight:bold}"
       "svg text.small{font-size:10px;fill:#555}.grid{display:flex;flex-wrap:wrap}"
       "</style></head><body>\n";
  h << "<h1>" << Escape(options.title) << "</h1>\n<p>";
  if (!options.observations_path.empty())
    h << "Observations: <code>" << Escape(options.observations_path) << "</code>. ";
  h << record.num_observations << " observations, method <b>" << Escape(record.method)
    << "</b>, azimuth convention <code>" << AzimuthConventionName(conv) << "</code>.";
  if (!options.created.empty()) h << " Created " << Escape(options.created) << ".";
  h << "</p>\n";
}

void WriteParameters(const CalibrationRecord& record, std::ostringstream& h) {
  const EulerXyzDeg e = record.calibration.Euler();
  const EulerXyzDeg ie = record.calibration.InverseEuler();
  const Eigen::Vector3d& t = record.calibration.translation_in_gimbal;
  // Parameters.
  auto sigma = [&](int k, double unit, const char* fmt) -> std::string {
    if (!record.has_sigma) return "&#8211;";
    if (!record.sigma[k].value) return "<span class=\"warn\">not determined</span>";
    return Num(*record.sigma[k].value * unit, fmt);
  };
  h << "<h2 id=\"parameters\">Parameters</h2>\n<table><tr><th "
       "class=\"l\">parameter</th><th>value</th><th>one sigma</th>"
       "<th class=\"l\">unit</th></tr>\n";
  const double values[7] = {
      e.roll_deg, e.pitch_deg, e.yaw_deg, t.x(), t.y(), t.z(), record.calibration.pitch_offset_deg};
  const char* names[7] = {"roll (about X)", "pitch (about Y)", "yaw (about Z)", "tx", "ty", "tz",
                          "pitch offset d"};
  for (int k = 0; k < 7; ++k) {
    // Value and sigma in one unit: arcsec for angles under a degree, deg above.
    const bool angle = k <= kYaw || k == kPitchOffset;
    const bool arcsec = angle && std::abs(values[k]) < 1.0;
    const double unit = arcsec ? 3600.0 : 1.0;
    h << "<tr><td class=\"l\">" << names[k] << "</td><td>"
      << Num(values[k] * unit, arcsec  ? "%.3f"
                               : angle ? "%.7f"
                                       : "%.5f")
      << "</td><td>" << sigma(k, unit, "%.3g") << "</td><td class=\"l\">"
      << (arcsec  ? "arcsec"
          : angle ? "deg"
                  : "length unit")
      << "</td></tr>\n";
  }
  h << "</table>\n<p>Inverse rotation R<sup>T</sup> (guidance), X-Y-Z angles from R<sup>T</sup>: "
       "roll "
    << Num(ie.roll_deg, "%.7f") << ", pitch " << Num(ie.pitch_deg, "%.7f") << ", yaw "
    << Num(ie.yaw_deg, "%.7f") << " deg.</p>\n";
  if (record.has_sigma) {
    for (int k = 0; k < 7; ++k) {
      if (!record.sigma[k].value && !record.sigma[k].reason.empty())
        h << "<p class=\"warn\">" << ParameterName(k) << ": " << Escape(record.sigma[k].reason)
          << "</p>\n";
    }
  }

  // Fit statistics.
}

void WriteStatistics(const CalibrationRecord& record, const std::vector<ObservationResidual>& res,
                     std::ostringstream& h) {
  int outliers = 0;
  for (const ObservationResidual& r : res) outliers += r.outlier;
  h << "<h2 id=\"statistics\">Fit statistics</h2>\n<table>";
  h << "<tr><td class=\"l\">RMS azimuth (the paper's RMSe1)</td><td>"
    << Num(record.rms_az_deg * 3600, "%.4f") << " arcsec</td></tr>";
  h << "<tr><td class=\"l\">RMS elevation (RMSe2)</td><td>" << Num(record.rms_el_deg * 3600, "%.4f")
    << " arcsec</td></tr>";
  h << "<tr><td class=\"l\">sky RMS (TPOINT)</td><td>" << Num(record.sky_rms_arcsec, "%.4f")
    << " arcsec</td></tr>";
  h << "<tr><td class=\"l\">outliers</td><td>" << outliers << " of " << res.size() << "</td></tr>";
  if (record.refinement) {
    const RefinementRecord& f = *record.refinement;
    auto row = [&](const char* label, const std::string& text) {
      h << "<tr><td class=\"l\">" << label << "</td><td>" << Escape(text) << "</td></tr>";
    };
    row("loss", f.loss);
    row("a posteriori variance factor", Num(f.variance_factor, "%.4g"));
    row("redundancy", std::to_string(f.redundancy));
    row("solver iterations", std::to_string(f.iterations));
    row("converged", f.converged ? "true" : "false");
    row("time (s)", Num(f.seconds, "%.4g"));
  }
  if (record.paper_flow)
    h << "<tr><td class=\"l\">paper flow converged</td><td>"
      << (record.paper_flow->converged ? "true" : "false") << "</td></tr>";
  h << "</table>\n";
  h << TermsTable(record.terms);
  if (record.refinement && !record.refinement->identifiability.determined) {
    h << "<p class=\"warn\"><b>Not every parameter is determined by the data.</b></p><ul>";
    for (const std::string& u : record.refinement->identifiability.undetermined)
      h << "<li>" << Escape(u) << "</li>";
    h << "</ul>\n";
  }
  if (record.refinement) {
    for (const std::string& w : record.refinement->warnings)
      h << "<p class=\"warn\">warning: " << Escape(w) << "</p>\n";
  }
}

void WriteResidualPlots(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                        AzimuthConvention conv, std::ostringstream& h) {
  std::vector<Point> az_az, az_el, el_az, el_el, r_r, r_el;
  double el_lo = 90, el_hi = -90, range_lo = 1e300, range_hi = -1e300;
  for (size_t i = 0; i < res.size(); ++i) {
    if (res[i].masked) continue;
    const Observation& o = set.observations[i];
    const AzEl ref = AzElFromVector(o.target_in_local, conv);
    const double da = res[i].az_deg * std::cos(DegToRad(ref.el_deg)) * 3600,
                 de = res[i].el_deg * 3600;
    az_az.push_back({ref.az_deg, da, res[i].outlier});
    az_el.push_back({ref.el_deg, da, res[i].outlier});
    el_az.push_back({ref.az_deg, de, res[i].outlier});
    el_el.push_back({ref.el_deg, de, res[i].outlier});
    el_lo = std::min(el_lo, ref.el_deg), el_hi = std::max(el_hi, ref.el_deg);
    if (o.has_gimbal_range() && !o.reference_is_direction) {
      r_r.push_back({o.gimbal_range, res[i].range, res[i].outlier});
      r_el.push_back({ref.el_deg, res[i].range, res[i].outlier});
      range_lo = std::min(range_lo, o.gimbal_range), range_hi = std::max(range_hi, o.gimbal_range);
    }
  }
  h << "<h2 id=\"residuals\">Residuals (reference minus model)</h2>\n<p>Azimuth residuals are "
       "shown times cos(elevation) (on-sky). Outliers are drawn in red (at the edge of the plot, "
       "as "
       "a triangle, when beyond the inliers' scale); the orange line is the binned mean of the "
       "inliers.</p><div class=\"grid\">";
  h << ResidualPlot("azimuth residual vs azimuth", "azimuth (deg)", "dA cos E (arcsec)", az_az, 0,
                    360);
  h << ResidualPlot("azimuth residual vs elevation", "elevation (deg)", "dA cos E (arcsec)", az_el,
                    el_lo, el_hi);
  h << ResidualPlot("elevation residual vs azimuth", "azimuth (deg)", "dE (arcsec)", el_az, 0, 360);
  h << ResidualPlot("elevation residual vs elevation", "elevation (deg)", "dE (arcsec)", el_el,
                    el_lo, el_hi);
  if (!r_r.empty()) {
    h << ResidualPlot("range residual vs range", "laser range (length unit)",
                      "range residual (length unit)", r_r, range_lo, range_hi);
    h << ResidualPlot("range residual vs elevation", "elevation (deg)",
                      "range residual (length unit)", r_el, el_lo, el_hi);
  }
  h << "</div>\n<h2 id=\"sky\">Sky plot of the residual vectors</h2>\n<div>"
    << SkyPlot(set, res, conv) << "</div>\n";
}

// Baarda's reliability over the sky (docs/statistics.md): the redundancy number and the minimal
// detectable bias of every tested observation against azimuth and elevation; rejected ones red.
void WriteReliabilityPlots(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                           const CalibrationRecord& record, AzimuthConvention conv,
                           std::ostringstream& h) {
  std::vector<Point> r_az, r_el, m_az, m_el;
  for (size_t i = 0; i < res.size(); ++i) {
    if (!std::isfinite(res[i].redundancy)) continue;
    const AzEl ref = AzElFromVector(set.observations[i].target_in_local, conv);
    r_az.push_back({ref.az_deg, res[i].redundancy, res[i].rejected});
    r_el.push_back({ref.el_deg, res[i].redundancy, res[i].rejected});
    m_az.push_back({ref.az_deg, res[i].mdb_arcsec, res[i].rejected});
    m_el.push_back({ref.el_deg, res[i].mdb_arcsec, res[i].rejected});
  }
  if (r_az.empty() || !record.refinement) return;
  const RefinementRecord& f = *record.refinement;
  char buf[400];
  std::snprintf(buf, sizeof(buf),
                "w-test at family-wise alpha %g over %d components (critical |w| %.2f): %d beyond, "
                "%d rejected by data snooping. Reliability at power %g: smallest redundancy "
                "number %.3f, largest MDB %.1f arcsec, largest bias-to-noise ratio %.2f.",
                f.w_test.alpha, f.w_test.num_tests, f.w_test.critical_value, f.num_beyond_critical,
                f.num_rejected, f.w_test.power, f.min_redundancy, f.max_mdb_arcsec, f.max_bnr);
  h << "<h2 id=\"reliability\">Tests and reliability</h2>\n<p>" << Escape(buf)
    << " A small redundancy number (an observation the others hardly check) means a large "
       "minimal detectable bias; rejected observations are red.</p><div class=\"grid\">";
  // At most 1000 points a plot (every rejected one drawn): the report stays small at 1e6.
  auto plot = [&](const char* title, const char* xlabel, const char* ylabel,
                  const std::vector<Point>& points, double xmin, double xmax) {
    SvgPlotOptions o = SvgAxes(title, xlabel, ylabel, xmin, xmax);
    o.max_points = 1000;
    return RenderSvgPlot({SeriesOf(points)}, o);
  };
  const double none = std::nan("");
  h << plot("redundancy number vs azimuth", "azimuth (deg)", "r", r_az, 0, 360);
  h << plot("redundancy number vs elevation", "elevation (deg)", "r", r_el, none, none);
  h << plot("MDB of the angles vs azimuth", "azimuth (deg)", "MDB (arcsec)", m_az, 0, 360);
  h << plot("MDB of the angles vs elevation", "elevation (deg)", "MDB (arcsec)", m_el, none, none);
  h << "</div>\n";
}

void WriteConvergence(const CalibrationRecord& record,
                      const std::vector<PaperFlowPass>& paper_passes, bool paper_diverged,
                      std::ostringstream& h) {
  // Convergence.
  h << "<h2 id=\"convergence\">Convergence</h2>\n<div class=\"grid\">";
  if (!paper_passes.empty()) {
    std::vector<Point> p;
    for (size_t i = 0; i < paper_passes.size(); ++i)
      p.push_back({static_cast<double>(i + 1),
                   std::hypot(paper_passes[i].rms_az_deg, paper_passes[i].rms_el_deg) * 3600,
                   false});
    const bool diverged = record.paper_flow ? record.paper_flow->diverged
                                            : paper_passes.size() > 1 &&
                                                  !std::isfinite(paper_passes.back().offset_deg);
    h << Plot(std::string("paper's flow: RMS per pass") +
                  (paper_diverged || diverged ? " (diverged)" : ""),
              "pass", "RMS (arcsec)", p, true, true, 1, std::max<double>(2, p.size()));
  } else {
    h << "<p>The paper's flow was not run.</p>";
  }
  if (record.refinement && !record.refinement->iteration_costs.empty()) {
    std::vector<Point> p;
    int k = 0;
    for (double c : record.refinement->iteration_costs)
      p.push_back({static_cast<double>(k++), c, false});
    h << Plot("refinement: cost per solver iteration", "iteration (all solves)", "cost", p, true,
              true, 0, std::max<double>(1, p.size() - 1));
  }
}

}  // namespace

std::string RenderHtmlReport(const CalibrationRecord& record, const ObservationSet& set,
                             const std::vector<PaperFlowPass>& paper_passes,
                             const ReportOptions& options) {
  std::vector<ObservationResidual> res = record.residuals;
  if (res.size() != set.observations.size())
    res = ComputeResiduals(record.calibration, set, nullptr);
  std::ostringstream h;
  WriteHead(record, options, h);
  WriteParameters(record, h);
  WriteStatistics(record, res, h);
  WriteResidualPlots(set, res, record.calibration.convention, h);
  WriteReliabilityPlots(set, res, record, record.calibration.convention, h);
  WriteConvergence(record, paper_passes, options.paper_flow_diverged, h);
  h << "</div>\n<p class=\"small\">eocal " << kVersion << "</p>\n</body></html>\n";
  return h.str();
}

}  // namespace eocal
