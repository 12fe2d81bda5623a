#include "eocal/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "eocal/error.h"
#include "eocal/residuals.h"
#include "eocal/version.h"
#include "report/svg_plot.h"

namespace eocal {
namespace {

std::string Escape(const std::string& s) { return XmlEscape(s); }

std::string Num(double v, const char* fmt = "%.6g") { return ReportNumber(v, fmt); }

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

// Which of many observations a plot draws, so that the report stays small and fast at 1e6: every
// k-th of the plain points (at most about max_plain) and of the highlighted ones (outliers,
// rejected: every one up to max_highlighted, else every k-th), decided in the order of the
// observations, the same for every plot of a group. Only the drawn points are collected.
class DrawnSample {
 public:
  static constexpr size_t kMaxPlain = 2000, kMaxHighlighted = 1000;
  DrawnSample(size_t num_plain, size_t num_highlighted, size_t max_plain = kMaxPlain,
              size_t max_highlighted = kMaxHighlighted)
      : plain_step_(Step(num_plain, max_plain)),
        highlighted_step_(Step(num_highlighted, max_highlighted)),
        num_highlighted_(num_highlighted) {}
  // Whether the next point is drawn (call once per point, in order).
  bool Take(bool highlighted) {
    return highlighted ? highlighted_seen_++ % highlighted_step_ == 0
                       : plain_seen_++ % plain_step_ == 0;
  }
  // For a caption: "" when every highlighted point is drawn, else which are.
  std::string HighlightedNote(const char* what) const {
    if (highlighted_step_ == 1) return "";
    return " (one in " + std::to_string(highlighted_step_) + " of the " +
           std::to_string(num_highlighted_) + " " + what + " drawn)";
  }

 private:
  static size_t Step(size_t n, size_t max) { return std::max<size_t>(1, (n + max - 1) / max); }
  size_t plain_step_, highlighted_step_, num_highlighted_;
  size_t plain_seen_ = 0, highlighted_seen_ = 0;
};

// A residual plot's data: the drawn points and, over every inlier, the y range and the binned
// mean (kBins over [xmin, xmax]).
struct ResidualSeries {
  static constexpr int kBins = 18;
  ResidualSeries(double x_lo, double x_hi) : xmin(x_lo), xmax(x_hi) {}
  void Add(double x, double y, bool outlier, bool drawn) {
    if (drawn) points.push_back({x, y, outlier});
    if (outlier || !std::isfinite(y)) return;
    lo = std::min(lo, y), hi = std::max(hi, y);
    const int b = std::clamp(static_cast<int>((x - xmin) / (xmax - xmin) * kBins), 0, kBins - 1);
    sum[b] += y;
    ++count[b];
  }
  std::vector<Point> points;
  double xmin, xmax, lo = 1e300, hi = -1e300;
  double sum[kBins] = {};
  int count[kBins] = {};
};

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

// A residual scatter plot: the drawn points (outliers in red, at the edge when beyond the
// inliers' scale), and the binned mean of every inlier as an orange line.
std::string ResidualPlot(const std::string& title, const std::string& xlabel,
                         const std::string& ylabel, const ResidualSeries& data) {
  const SvgSeries scatter = SeriesOf(data.points);
  SvgSeries mean;
  mean.name = "binned mean";
  mean.color = "#ff7f0e";
  mean.line = true;
  mean.markers = false;
  for (int b = 0; b < ResidualSeries::kBins; ++b) {
    if (data.count[b] == 0) continue;
    mean.x.push_back(data.xmin + (b + 0.5) * (data.xmax - data.xmin) / ResidualSeries::kBins);
    mean.y.push_back(data.sum[b] / data.count[b]);
  }
  SvgPlotOptions options = SvgAxes(title, xlabel, ylabel, data.xmin, data.xmax);
  options.max_points = data.points.size();  // already the drawn sample
  if (data.lo <= data.hi) {  // scaled to the inliers; outliers beyond are drawn at the edge
    const double pad = 0.08 * std::max(data.hi - data.lo, 1e-9);
    options.ymin = data.lo - pad;
    options.ymax = data.hi + pad;
  }
  return RenderSvgPlot({scatter, mean}, options);
}

// The extent of the references' elevations and of the laser ranges, and the counts of the
// plotted observations (not masked; with a range), inliers and outliers.
struct PlotExtent {
  double el_lo = 90, el_hi = -90, range_lo = 1e300, range_hi = -1e300;
  size_t inliers = 0, outliers = 0, range_inliers = 0, range_outliers = 0;
};

bool HasRangeResidual(const Observation& o) {
  return o.has_gimbal_range() && !o.reference_is_direction;
}

PlotExtent ExtentOf(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                    AzimuthConvention conv) {
  PlotExtent e;
  for (size_t i = 0; i < res.size(); ++i) {
    if (res[i].masked) continue;
    const Observation& o = set.observations[i];
    const double el = AzElFromVector(o.target_in_local, conv).el_deg;
    e.el_lo = std::min(e.el_lo, el), e.el_hi = std::max(e.el_hi, el);
    (res[i].outlier ? e.outliers : e.inliers)++;
    if (!HasRangeResidual(o)) continue;
    e.range_lo = std::min(e.range_lo, o.gimbal_range);
    e.range_hi = std::max(e.range_hi, o.gimbal_range);
    (res[i].outlier ? e.range_outliers : e.range_inliers)++;
  }
  return e;
}

// Polar sky plot: azimuth clockwise from North at the top, zenith at the centre, the horizon
// (and below) at the rim; each observation an arrow of its residual (scaled), outliers in red.
std::string SkyPlot(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                    AzimuthConvention convention, const PlotExtent& extent) {
  const double size = 460, c = size / 2, radius = 190;
  // The rim at the lowest plotted elevation (or the horizon), rounded down to 10 degrees.
  const double min_el = std::floor(std::min(0.0, extent.el_lo) / 10.0) * 10.0;
  std::vector<double> mags;
  for (const ObservationResidual& r : res)
    if (!r.outlier) mags.push_back(std::hypot(r.az_deg, r.el_deg));
  // The 90th percentile (the value a sort would put there).
  const size_t at = mags.size() * 9 / 10;
  if (!mags.empty()) std::nth_element(mags.begin(), mags.begin() + at, mags.end());
  const double typical = mags.empty() ? 0.0 : mags[at];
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
  // At most about 2000 inlier arrows and 1000 outliers (DrawnSample).
  DrawnSample drawn(extent.inliers, extent.outliers);
  for (size_t i = 0; i < res.size(); ++i) {
    if (res[i].masked || !drawn.Take(res[i].outlier)) continue;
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
    << " arcsec (90th percentile of the inliers); red circles: outliers"
    << Escape(drawn.HighlightedNote("outliers")) << "</text>";
  s << "</svg>";
  return s.str();
}

// The fitted axis and range terms: value, sigma and t-statistic, each in the term's unit.
std::string TermsTable(const std::vector<TermEstimate>& terms, const std::string& length_unit) {
  if (terms.empty()) return "";
  std::ostringstream h;
  h << "<h2 id=\"terms\">Terms</h2>\n<table><tr><th>term</th><th>value</th><th>sigma</th>"
       "<th>unit</th><th>t</th></tr>";
  for (const TermEstimate& t : terms) {
    h << "<tr><td class=\"l\">" << t.name() << "</td><td>" << FormatTermNumber(t.value)
      << "</td><td>"
      << (t.sigma.value ? FormatTermNumber(*t.sigma.value)
                        : "<span class=\"warn\">" + Escape(t.sigma.reason) + "</span>")
      << "</td><td>" << Escape(UnitText(InfoOfTerm(t.term), length_unit)) << "</td><td>"
      << (t.t_statistic() ? Num(*t.t_statistic(), "%.1f") : std::string("&#8211;")) << "</td></tr>";
  }
  h << "</table>\n";
  return h.str();
}

void WriteHead(const CalibrationRecord& record, const ReportOptions& options,
               std::ostringstream& h) {
  const AzimuthConvention conv = record.calibration.convention;
  h << HtmlReportHead(options.title);
  h << "<h1>" << Escape(options.title) << "</h1>\n<p>";
  if (!options.observations_path.empty())
    h << "Observations: <code>" << Escape(options.observations_path) << "</code>. ";
  h << record.num_observations << " observations, method <b>" << Escape(record.method)
    << "</b>, azimuth convention <code>" << AzimuthConventionName(conv) << "</code>.";
  if (!options.created.empty()) h << " Created " << Escape(options.created) << ".";
  h << "</p>\n";
}

// The verdict in a box at the top: usable or not and why, with the pointing error to expect.
void WriteVerdict(const CalibrationRecord& record, std::ostringstream& h) {
  h << "<div id=\"verdict\" style=\"border:2px solid " << (record.usable ? "#393" : "#c33")
    << ";padding:8px 14px;margin:12px 0;max-width:900px\"><b style=\"font-size:1.2em\">"
    << (record.usable ? "Usable" : "NOT USABLE") << "</b>";
  if (std::isfinite(record.predicted_pointing_arcsec)) {
    h << " &#8212; predicted pointing error <b>" << Num(record.predicted_pointing_arcsec, "%.3g")
      << " arcsec</b> RMS on the sky at the survey's directions and ranges ("
      << Escape(PredictedPointingSourceText(record)) << ")";
  }
  if (!record.unusable_reasons.empty()) {
    h << "<ul>";
    for (const std::string& reason : record.unusable_reasons)
      h << "<li class=\"warn\">" << Escape(reason) << "</li>";
    h << "</ul>";
  }
  h << "</div>\n";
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
       "class=\"l\">parameter</th><th>value</th><th>one sigma</th></tr>\n";
  const double values[7] = {
      e.roll_deg, e.pitch_deg, e.yaw_deg, t.x(), t.y(), t.z(), record.calibration.pitch_offset_deg};
  const char* names[7] = {"roll (about X)", "pitch (about Y)", "yaw (about Z)", "tx", "ty", "tz",
                          "pitch offset d"};
  for (int k = 0; k < 7; ++k) {
    // As everywhere (terminal, JSON, Python): angles in deg with their sigmas in arcsec,
    // lengths and their sigmas in the survey's length unit.
    const bool angle = k <= kYaw || k == kPitchOffset;
    const std::string unit = angle ? "deg" : record.length_unit;
    h << "<tr><td class=\"l\">" << names[k] << "</td><td>"
      << Num(values[k], angle ? "%.7f" : "%.5f") << " " << Escape(unit) << "</td><td>"
      << sigma(k, angle ? 3600.0 : 1.0, "%.3g") << " " << (angle ? "arcsec" : Escape(unit))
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
                     const ReportOptions& options, std::ostringstream& h) {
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
    row("a posteriori variance factor", Num(f.summary.variance_factor, "%.4g"));
    row("redundancy", std::to_string(f.summary.redundancy));
    row("solver iterations", std::to_string(f.summary.num_iterations));
    row("converged", f.summary.converged ? "true" : "false");
    row("time (s)", Num(f.summary.seconds, "%.4g"));
  }
  if (record.paper_flow)
    h << "<tr><td class=\"l\">paper flow converged</td><td>"
      << (record.paper_flow->converged ? "true" : "false") << "</td></tr>";
  h << "</table>\n";
  if (options.tpoint_terms.empty()) {
    h << TermsTable(record.terms, record.length_unit);
  } else {
    h << "<h2 id=\"terms\">Terms (TPOINT)</h2>\n<p>" << Escape(options.tpoint_note)
      << "</p>\n<table><tr><th>term</th><th>value</th><th>sigma</th><th>unit</th></tr>";
    for (const ReportOptions::TpointTerm& t : options.tpoint_terms)
      h << "<tr><td class=\"l\">" << Escape(t.name) << "</td><td>" << Num(t.value_arcsec, "%+.4f")
        << "</td><td>" << Num(t.sigma_arcsec, "%.4f") << "</td><td>arcsec</td></tr>";
    h << "</table>\n";
  }
  if (record.refinement && !record.refinement->summary.IsFullyDetermined()) {
    h << "<p class=\"warn\"><b>Not every parameter is determined by the data.</b></p><ul>";
    for (const std::string& u : record.refinement->summary.undetermined)
      h << "<li>" << Escape(u) << "</li>";
    h << "</ul>\n";
  }
  if (record.refinement) {
    for (const std::string& w : record.refinement->summary.warnings)
      h << "<p class=\"warn\">warning: " << Escape(w) << "</p>\n";
  }
}

void WriteResidualPlots(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                        AzimuthConvention conv, std::ostringstream& h) {
  const std::string& length_unit = set.length_unit;
  const PlotExtent e = ExtentOf(set, res, conv);
  ResidualSeries az_az(0, 360), az_el(e.el_lo, e.el_hi), el_az(0, 360), el_el(e.el_lo, e.el_hi);
  ResidualSeries r_r(e.range_lo, e.range_hi), r_el(e.el_lo, e.el_hi);
  DrawnSample angles(e.inliers, e.outliers), ranges(e.range_inliers, e.range_outliers);
  for (size_t i = 0; i < res.size(); ++i) {
    if (res[i].masked) continue;
    const Observation& o = set.observations[i];
    const AzEl ref = AzElFromVector(o.target_in_local, conv);
    const double da = res[i].az_deg * std::cos(DegToRad(ref.el_deg)) * 3600,
                 de = res[i].el_deg * 3600;
    const bool out = res[i].outlier, drawn = angles.Take(out);
    az_az.Add(ref.az_deg, da, out, drawn);
    az_el.Add(ref.el_deg, da, out, drawn);
    el_az.Add(ref.az_deg, de, out, drawn);
    el_el.Add(ref.el_deg, de, out, drawn);
    if (!HasRangeResidual(o)) continue;
    const bool range_drawn = ranges.Take(out);
    r_r.Add(o.gimbal_range, res[i].range, out, range_drawn);
    r_el.Add(ref.el_deg, res[i].range, out, range_drawn);
  }
  h << "<h2 id=\"residuals\">Residuals (reference minus model)</h2>\n<p>Azimuth residuals are "
       "shown times cos(elevation) (on-sky). Outliers are drawn in red"
    << Escape(angles.HighlightedNote("outliers"));
  // The range plots draw their own sample (of the observations with a range): named when it
  // differs.
  const std::string range_note = ranges.HighlightedNote("outliers with a range");
  if (e.range_outliers != e.outliers && !range_note.empty())
    h << ", in the range plots" << Escape(range_note);
  h << " (at the edge of the plot, as a triangle, when beyond the inliers' scale); at most about "
    << DrawnSample::kMaxPlain
    << " inliers are drawn per plot; the orange line is the binned mean of every inlier.</p>"
       "<div class=\"grid\">";
  h << ResidualPlot("azimuth residual vs azimuth", "azimuth (deg)", "dA cos E (arcsec)", az_az);
  h << ResidualPlot("azimuth residual vs elevation", "elevation (deg)", "dA cos E (arcsec)", az_el);
  h << ResidualPlot("elevation residual vs azimuth", "azimuth (deg)", "dE (arcsec)", el_az);
  h << ResidualPlot("elevation residual vs elevation", "elevation (deg)", "dE (arcsec)", el_el);
  if (e.range_inliers + e.range_outliers > 0) {
    h << ResidualPlot("range residual vs range", "laser range (" + length_unit + ")",
                      "range residual (" + length_unit + ")", r_r);
    h << ResidualPlot("range residual vs elevation", "elevation (deg)",
                      "range residual (" + length_unit + ")", r_el);
  }
  h << "</div>\n<h2 id=\"sky\">Sky plot of the residual vectors</h2>\n<div>"
    << SkyPlot(set, res, conv, e) << "</div>\n";
}

// Baarda's reliability over the sky (docs/statistics.md): the redundancy number and the minimal
// detectable bias of every tested observation against azimuth and elevation; rejected ones red.
void WriteReliabilityPlots(const ObservationSet& set, const std::vector<ObservationResidual>& res,
                           const CalibrationRecord& record, AzimuthConvention conv,
                           std::ostringstream& h) {
  if (!record.refinement) return;
  // The tested observations: how many (plain and rejected), and those at the extremes of the
  // plotted quantities, always drawn so that the axes span every one.
  size_t plain = 0, rejected = 0;
  int extreme[6] = {-1, -1, -1, -1, -1, -1};  // min and max of r, MDB, elevation
  double lo_hi[6] = {1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
  for (size_t i = 0; i < res.size(); ++i) {
    if (!std::isfinite(res[i].redundancy)) continue;
    (res[i].rejected ? rejected : plain)++;
    const double el = AzElFromVector(set.observations[i].target_in_local, conv).el_deg;
    const double v[3] = {res[i].redundancy, res[i].mdb_arcsec, el};
    for (int k = 0; k < 3; ++k) {
      if (v[k] < lo_hi[2 * k]) lo_hi[2 * k] = v[k], extreme[2 * k] = static_cast<int>(i);
      if (v[k] > lo_hi[2 * k + 1])
        lo_hi[2 * k + 1] = v[k], extreme[2 * k + 1] = static_cast<int>(i);
    }
  }
  if (plain + rejected == 0) return;
  // At most about 1000 points a plot (every rejected one up to 1000): small at 1e6.
  DrawnSample sample(plain, rejected, 1000, 1000);
  std::vector<Point> r_az, r_el, m_az, m_el;
  for (size_t i = 0; i < res.size(); ++i) {
    if (!std::isfinite(res[i].redundancy)) continue;
    const bool taken = sample.Take(res[i].rejected);
    if (!taken && std::find(extreme, extreme + 6, static_cast<int>(i)) == extreme + 6) continue;
    const AzEl ref = AzElFromVector(set.observations[i].target_in_local, conv);
    r_az.push_back({ref.az_deg, res[i].redundancy, res[i].rejected});
    r_el.push_back({ref.el_deg, res[i].redundancy, res[i].rejected});
    m_az.push_back({ref.az_deg, res[i].mdb_arcsec, res[i].rejected});
    m_el.push_back({ref.el_deg, res[i].mdb_arcsec, res[i].rejected});
  }
  const RefineSummary& f = record.refinement->summary;
  char buf[400];
  std::snprintf(buf, sizeof(buf),
                "w-test at family-wise alpha %g over %d components (critical |w| %.2f): %d beyond, "
                "%d rejected by data snooping. Reliability at power %g: smallest redundancy "
                "number %.3f, largest MDB %.1f arcsec, largest bias-to-noise ratio %.2f.",
                f.w_test.alpha, f.w_test.num_tests, f.w_test.critical_value, f.num_beyond_critical,
                f.num_rejected, f.w_test.power, f.min_redundancy, f.max_mdb_arcsec, f.max_bnr);
  h << "<h2 id=\"reliability\">Tests and reliability</h2>\n<p>" << Escape(buf)
    << " A small redundancy number (an observation the others hardly check) means a large "
       "minimal detectable bias; rejected observations are red"
    << Escape(sample.HighlightedNote("rejected")) << ".</p><div class=\"grid\">";
  auto plot = [&](const char* title, const char* xlabel, const char* ylabel,
                  const std::vector<Point>& points, double xmin, double xmax) {
    SvgPlotOptions o = SvgAxes(title, xlabel, ylabel, xmin, xmax);
    o.max_points = points.size();  // already the drawn sample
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
                      const std::string& note, std::ostringstream& h) {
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
    if (!note.empty()) h << "<p class=\"small\">" << Escape(note) << ".</p>";
  } else {
    h << "<p>The paper's flow was not run.</p>";
  }
  if (record.refinement && !record.refinement->summary.iteration_costs.empty()) {
    std::vector<Point> p;
    int k = 0;
    for (double c : record.refinement->summary.iteration_costs)
      p.push_back({static_cast<double>(k++), c, false});
    h << Plot("refinement: cost per solver iteration", "iteration (all solves)", "cost", p, true,
              true, 0, std::max<double>(1, p.size() - 1));
  }
}

}  // namespace

std::vector<PaperFlowPass> PaperFlowForReport(const PaperFlowOptions& options,
                                              const ObservationSet& set, bool* diverged,
                                              std::string* note) {
  PaperFlowOptions po = options;
  po.max_iterations = std::min(po.max_iterations, 300);
  const size_t n = set.size();
  const size_t step = (n + kReportFlowSample - 1) / kReportFlowSample;
  ObservationSet sample;
  if (step > 1) {
    sample.convention = set.convention;
    sample.source_name = set.source_name;
    for (size_t i = 0; i < n; i += step) sample.Add(set.observations[i], set.id(i));
    *note = "the paper's flow on one observation in " + std::to_string(step) + " (" +
            std::to_string(sample.size()) + " of " + std::to_string(n) + ")";
  } else {
    note->clear();
  }
  Calibration ignored;
  PaperFlowSummary summary;
  *diverged = false;
  try {
    EstimatePaperFlow(po, step > 1 ? sample : set, &ignored, &summary);
  } catch (const Error&) {
    return {};  // no closed form on these data: the report says the flow was not run
  }
  *diverged = summary.diverged;
  return summary.passes;
}

std::string RenderHtmlReport(const CalibrationRecord& record, const ObservationSet& set,
                             const std::vector<PaperFlowPass>& paper_passes,
                             const ReportOptions& options) {
  // The record's residuals, or (when it has none for these observations) computed here.
  std::vector<ObservationResidual> computed;
  if (record.residuals.size() != set.observations.size())
    computed = ComputeResiduals(record.calibration, set, nullptr);
  const std::vector<ObservationResidual>& res =
      record.residuals.size() == set.observations.size() ? record.residuals : computed;
  std::ostringstream h;
  WriteHead(record, options, h);
  WriteVerdict(record, h);
  WriteParameters(record, h);
  WriteStatistics(record, res, options, h);
  WriteResidualPlots(set, res, record.calibration.convention, h);
  WriteReliabilityPlots(set, res, record, record.calibration.convention, h);
  WriteConvergence(record, paper_passes, options.paper_flow_diverged, options.paper_flow_note, h);
  h << "</div>\n<p class=\"small\">eocal " << kVersion << "</p>\n</body></html>\n";
  return h.str();
}

}  // namespace eocal
