// The site report of a network adjustment (network_report.h): the verdict, the trackers'
// parameters, a map of the site with the targets' error ellipses, and each tracker's residuals.
#include "eocal/network_report.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "eocal/angles.h"
#include "eocal/version.h"
#include "network/network_internal.h"
#include "report/svg_plot.h"

namespace eocal {
namespace {

using Html = std::ostringstream;

std::string Num(double v, const char* format = "%.6g") { return ReportNumber(v, format); }

void WriteVerdict(const NetworkResult& result, Html& h) {
  const std::vector<std::string> unusable = NetworkUnusableReasons(result);
  h << "<div id=\"verdict\" style=\"border:2px solid " << (unusable.empty() ? "#393" : "#c33")
    << ";padding:8px 14px;margin:12px 0;max-width:900px\"><b style=\"font-size:1.2em\">"
    << (unusable.empty() ? "Usable" : "NOT USABLE") << "</b>";
  h << " &#8212; variance factor " << Num(result.variance_factor, "%.4g") << " (redundancy "
    << result.redundancy << "), global test (alpha " << Num(result.global_test.alpha, "%g") << ") "
    << (result.global_test.accepted ? "accepted" : "<span class=\"warn\">rejected</span>") << "; "
    << result.num_outliers << " outlier reading(s) (" << result.num_outliers_kept
    << " kept in the fit), " << result.num_mis_surveyed << " mis-surveyed target(s); critical |w| "
    << Num(result.w_test.critical_value, "%.3f") << " (alpha " << Num(result.w_test.alpha, "%g")
    << " over " << result.w_test.num_tests << " tests).";
  if (!unusable.empty() || !result.warnings.empty()) {
    h << "<ul>";
    for (const std::string& reason : unusable)
      h << "<li class=\"warn\">" << XmlEscape(reason) << "</li>";
    for (const std::string& w : result.warnings) h << "<li>" << XmlEscape(w) << "</li>";
    h << "</ul>";
  }
  h << "</div>\n";
}

// A tracker's terms, value and sigma in their units ("CA 25.1 &#177; 1.2&#8243;, RC ...").
std::string TermsText(const NetworkTrackerResult& r, const std::string& length_unit) {
  std::string out;
  for (const TermEstimate& e : r.terms) {
    const std::string unit = e.term < kNumAxisTerms
                                 ? "&#8243;"
                                 : " " + XmlEscape(UnitText(InfoOfTerm(e.term), length_unit));
    out += std::string(out.empty() ? "" : ", ") + e.name() + " " + Num(e.value, "%.4g") +
           " &#177; " + Num(e.sigma.value.value_or(NAN), "%.2g") + unit;
  }
  return out;
}

void WriteTrackers(const Network& network, const NetworkResult& result, Html& h) {
  const std::string u = XmlEscape(network.length_unit);
  const bool terms = internal::TrackerBlockSize(network) > kNumParameters;  // a terms column
  h << "<h2>Trackers</h2>\n<table><tr><th class=\"l\">tracker</th><th>nominal e, n, u (" << u
    << ")</th><th>roll (deg)</th><th>pitch (deg)</th><th>yaw (deg)</th><th>T (" << u
    << ")</th><th>pitch offset d (deg)</th><th>readings</th><th>sky RMS (arcsec)</th>"
    << (terms ? "<th>terms</th>" : "") << "</tr>\n";
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    const NetworkTracker& t = network.trackers[k];
    const NetworkTrackerResult& r = result.trackers[k];
    const Eigen::Matrix<double, 7, 1> p = r.calibration.ParameterVector();
    auto sigma = [&](int i) { return std::sqrt(r.covariance(i, i)); };
    h << "<tr><td class=\"l\">" << XmlEscape(t.name) << "</td><td>"
      << Num(t.nominal_in_site.x(), "%.3f") << ", " << Num(t.nominal_in_site.y(), "%.3f") << ", "
      << Num(t.nominal_in_site.z(), "%.3f") << "</td>";
    for (int i : {0, 1, 2})
      h << "<td>" << Num(p[i], "%.7f") << " &#177; " << Num(sigma(i) * 3600, "%.2g")
        << "&#8243;</td>";
    h << "<td>" << Num(p[3], "%.4f") << ", " << Num(p[4], "%.4f") << ", " << Num(p[5], "%.4f")
      << " &#177; " << Num(sigma(3), "%.2g") << ", " << Num(sigma(4), "%.2g") << ", "
      << Num(sigma(5), "%.2g") << "</td><td>" << Num(p[6], "%.7f") << " &#177; "
      << Num(sigma(6) * 3600, "%.2g") << "&#8243;</td><td>" << r.num_observations << "</td><td>"
      << Num(r.sky_rms_arcsec, "%.3f") << "</td>";
    if (terms) h << "<td>" << TermsText(r, network.length_unit) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
}

// The targets the map draws: every known one, every one with a flag, then every k-th unknown
// one up to the limit.
std::vector<int> MapTargets(const Network& network, const NetworkResult& result,
                            const std::vector<char>& has_outlier, int limit) {
  std::vector<int> first, rest;
  for (size_t j = 0; j < network.targets.size(); ++j)
    (network.targets[j].known || result.targets[j].mis_surveyed || has_outlier[j] ? first : rest)
        .push_back(static_cast<int>(j));
  const int room = std::max(0, limit - static_cast<int>(first.size()));
  const size_t stride = rest.empty() || room == 0 ? 1 : (rest.size() + room - 1) / room;
  for (size_t a = 0; room > 0 && a < rest.size(); a += stride) first.push_back(rest[a]);
  return first;
}

// The 95% ellipse of a horizontal covariance: semi-axes (length unit) and the angle of the major
// one from east (rad).
struct Ellipse {
  double major = 0.0, minor = 0.0, angle = 0.0;
};
Ellipse EllipseOf(const Eigen::Matrix3d& covariance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(covariance.topLeftCorner<2, 2>());
  constexpr double k95 = 2.4477;  // sqrt of chi2(2) at 0.95
  Ellipse e;
  e.major = k95 * std::sqrt(std::max(eig.eigenvalues()[1], 0.0));
  e.minor = k95 * std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
  e.angle = std::atan2(eig.eigenvectors()(1, 1), eig.eigenvectors()(0, 1));
  return e;
}

// A 1, 2 or 5 times a power of 10 near x.
double RoundScale(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  const double f = x / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

void WriteMap(const Network& network, const NetworkResult& result,
              const NetworkReportOptions& options, Html& h) {
  std::vector<char> has_outlier(network.targets.size(), 0);
  for (size_t i = 0; i < result.readings.size(); ++i)
    if (result.readings[i].outlier) has_outlier[network.observations[i].target] = 1;
  const std::vector<int> drawn = MapTargets(network, result, has_outlier, options.max_map_targets);
  Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  double largest = 0.0;
  auto extend = [&](const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  };
  for (const NetworkTracker& t : network.trackers) extend(t.nominal_in_site);
  for (int j : drawn) {
    extend(result.targets[j].position_in_site);
    largest = std::max(largest, EllipseOf(result.targets[j].covariance).major);
  }
  const double size = 640.0, margin = 40.0;
  const double span = std::max((hi - lo).maxCoeff(), 1e-9);
  const double px = (size - 2 * margin) / span;  // pixels per length unit
  // The ellipses magnified to show: the largest about 4% of the map.
  const double magnify = largest > 0.0 ? RoundScale(0.04 * span / largest) : 1.0;
  auto x_of = [&](double e) { return margin + (e - lo.x()) * px; };
  auto y_of = [&](double n) { return size - margin - (n - lo.y()) * px; };
  h << "<h2>Site map</h2>\n<svg class=\"plot\" width=\"" << size << "\" height=\"" << size + 30
    << "\" xmlns=\"http://www.w3.org/2000/svg\">";
  for (int j : drawn) {
    const NetworkTargetResult& r = result.targets[j];
    const Ellipse e = EllipseOf(r.covariance);
    const double cx = x_of(r.position_in_site.x()), cy = y_of(r.position_in_site.y());
    const bool known = network.targets[j].known;
    const char* color = r.mis_surveyed ? "#d62728" : known ? "#1f77b4" : "#2ca02c";
    h << "<ellipse cx=\"" << Num(cx, "%.1f") << "\" cy=\"" << Num(cy, "%.1f") << "\" rx=\""
      << Num(std::max(e.major * magnify * px, 0.5), "%.2f") << "\" ry=\""
      << Num(std::max(e.minor * magnify * px, 0.5), "%.2f") << "\" transform=\"rotate("
      << Num(-e.angle * kDegPerRad, "%.1f") << " " << Num(cx, "%.1f") << " " << Num(cy, "%.1f")
      << ")\" fill=\"none\" stroke=\"" << color << "\"/>";
    if (known)
      h << "<rect x=\"" << Num(cx - 2, "%.1f") << "\" y=\"" << Num(cy - 2, "%.1f")
        << "\" width=\"4\" height=\"4\" fill=\"" << color << "\"/>";
    else
      h << "<circle cx=\"" << Num(cx, "%.1f") << "\" cy=\"" << Num(cy, "%.1f")
        << "\" r=\"1.5\" fill=\"" << color << "\"/>";
    if (has_outlier[j])
      h << "<circle cx=\"" << Num(cx, "%.1f") << "\" cy=\"" << Num(cy, "%.1f")
        << "\" r=\"6\" fill=\"none\" stroke=\"#ff7f0e\" stroke-width=\"2\"/>";
    if (r.mis_surveyed || has_outlier[j])
      h << "<text x=\"" << Num(cx + 7, "%.1f") << "\" y=\"" << Num(cy - 7, "%.1f")
        << "\" class=\"small\">" << XmlEscape(network.targets[j].id) << "</text>";
  }
  for (const NetworkTracker& t : network.trackers) {
    const double cx = x_of(t.nominal_in_site.x()), cy = y_of(t.nominal_in_site.y());
    h << "<path d=\"M" << Num(cx, "%.1f") << "," << Num(cy - 7, "%.1f") << " L"
      << Num(cx + 6, "%.1f") << "," << Num(cy + 5, "%.1f") << " L" << Num(cx - 6, "%.1f") << ","
      << Num(cy + 5, "%.1f") << " z\" fill=\"#222\"/><text x=\"" << Num(cx + 8, "%.1f") << "\" y=\""
      << Num(cy + 4, "%.1f") << "\">" << XmlEscape(t.name) << "</text>";
  }
  h << "<text x=\"8\" y=\"" << size + 12 << "\" class=\"small\">East right, north up, "
    << Num(span, "%.0f") << " " << XmlEscape(network.length_unit)
    << " across; 95% error ellipses magnified " << Num(magnify, "%g") << "x; " << drawn.size()
    << " of " << network.targets.size() << " targets drawn.</text><text x=\"8\" y=\"" << size + 26
    << "\" class=\"small\">Triangles: trackers; squares: known targets (red: mis-surveyed); "
       "dots: unknown; orange rings: an outlier reading.</text></svg>\n";
}

// Tracker k's residuals against the gimbal azimuth and elevation, the outliers in red.
void WriteResidualPlots(const Network& network, const NetworkResult& result, Html& h) {
  h << "<h2>Residuals</h2>\n";
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    SvgSeries az, el;
    az.name = "azimuth (on the sky)", el.name = "elevation";
    el.color = "#2ca02c";
    for (size_t i = 0; i < network.observations.size(); ++i) {
      const NetworkObservation& o = network.observations[i];
      const NetworkReadingResidual& r = result.readings[i];
      if (o.tracker != static_cast<int>(k) || r.masked) continue;
      az.x.push_back(WrapDeg360(o.gimbal_az_deg)), az.y.push_back(r.az_arcsec);
      az.highlight.push_back(r.outlier);
      el.x.push_back(o.gimbal_el_deg), el.y.push_back(r.el_arcsec);
      el.highlight.push_back(r.outlier);
    }
    const std::string name = XmlEscape(network.trackers[k].name);
    h << "<div class=\"grid\">"
      << RenderSvgPlot({az}, SvgAxes(name + ": azimuth residual", "gimbal azimuth (deg)",
                                     "arcsec on the sky", 0.0, 360.0))
      << RenderSvgPlot({el},
                       SvgAxes(name + ": elevation residual", "gimbal elevation (deg)", "arcsec"))
      << "</div>\n";
  }
}

// The outlier readings (at most 50, largest whitened residual first) and the mis-surveyed
// targets.
void WriteFlags(const Network& network, const NetworkResult& result, Html& h) {
  std::vector<int> flagged;
  for (size_t i = 0; i < result.readings.size(); ++i)
    if (result.readings[i].outlier) flagged.push_back(static_cast<int>(i));
  std::sort(flagged.begin(), flagged.end(), [&](int a, int b) {
    return result.readings[a].whitened_rms > result.readings[b].whitened_rms;
  });
  h << "<h2>Outliers</h2>\n";
  if (flagged.empty()) h << "<p>No reading is an outlier.</p>\n";
  if (!flagged.empty()) {
    h << "<table><tr><th class=\"l\">tracker</th><th class=\"l\">target</th><th>line</th><th>az "
         "(arcsec)</th><th>el (arcsec)</th><th>whitened RMS</th><th>in the fit</th></tr>\n";
    for (size_t a = 0; a < flagged.size() && a < 50; ++a) {
      const NetworkObservation& o = network.observations[flagged[a]];
      const NetworkReadingResidual& r = result.readings[flagged[a]];
      h << "<tr><td class=\"l\">" << XmlEscape(network.trackers[o.tracker].name)
        << "</td><td class=\"l\">" << XmlEscape(network.targets[o.target].id) << "</td><td>"
        << o.source_line << "</td><td>" << Num(r.az_arcsec, "%.2f") << "</td><td>"
        << Num(r.el_arcsec, "%.2f") << "</td><td>" << Num(r.whitened_rms, "%.2f") << "</td><td>"
        << (r.in_fit ? "kept" : "no") << "</td></tr>\n";
    }
    h << "</table>\n";
    if (flagged.size() > 50) h << "<p>" << flagged.size() - 50 << " more in readings.csv.</p>\n";
  }
  for (size_t j = 0; j < result.targets.size(); ++j) {
    const NetworkTargetResult& r = result.targets[j];
    if (!r.mis_surveyed) continue;
    h << "<p class=\"warn\">Target " << XmlEscape(network.targets[j].id)
      << " is not where its survey says: shift (" << Num(r.shift.x(), "%.4f") << ", "
      << Num(r.shift.y(), "%.4f") << ", " << Num(r.shift.z(), "%.4f") << ") "
      << XmlEscape(network.length_unit) << ", w " << Num(r.w, "%.2f") << ".</p>\n";
  }
}

}  // namespace

std::string RenderNetworkReport(const Network& network, const NetworkResult& result,
                                const NetworkReportOptions& options) {
  Html h;
  h << HtmlReportHead(options.title) << "<h1>" << XmlEscape(options.title) << "</h1>\n<p>";
  if (!options.observations_path.empty())
    h << "Observations: <code>" << XmlEscape(options.observations_path) << "</code>. ";
  h << network.trackers.size() << " trackers, " << network.targets.size() << " targets, "
    << network.observations.size() << " readings; " << result.num_iterations << " iterations ("
    << XmlEscape(result.termination) << ").</p>\n";
  WriteVerdict(result, h);
  WriteTrackers(network, result, h);
  WriteMap(network, result, options, h);
  WriteFlags(network, result, h);
  WriteResidualPlots(network, result, h);
  h << "<p class=\"small\">eocal " << kVersion << "</p>\n</body></html>\n";
  return h.str();
}

}  // namespace eocal
