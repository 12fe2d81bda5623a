// Small self-contained SVG charts (scatter and line plots, linear or log axes, a legend), used by
// the HTML report and the accuracy study. No scripts, no external resources.
#ifndef EOCAL_SVG_PLOT_H_
#define EOCAL_SVG_PLOT_H_

#include <string>
#include <vector>

namespace eocal {

struct SvgSeries {
  std::string name;  // legend entry (empty: none)
  std::vector<double> x, y;
  std::vector<bool> highlight;  // optional, per point: drawn in red
  std::vector<double> y_error;  // optional, per point: a bar from y - e to y + e (linear y axes)
  std::string color = "#1f77b4";
  bool line = false;    // join the points
  bool markers = true;  // draw the points
  bool dashed = false;
  // The marker's shape: "circle" (default), "square", "diamond", and its radius (px; 0: 2, or 3
  // when highlighted).
  std::string marker = "circle";
  double marker_size = 0.0;
};

struct SvgPlotOptions {
  std::string title, xlabel, ylabel;
  double width = 420, height = 280;
  bool log_x = false, log_y = false;
  // The legend to the right of the plot area (this many px wide), not over the curves; 0: inside.
  double legend_width = 0.0;
  // Axis ranges; NaN: from the data. Points outside the y range are drawn at its edge as
  // triangles (e.g. outliers beyond the scale of the inliers).
  double xmin = 0.0 / 0.0, xmax = 0.0 / 0.0;
  double ymin = 0.0 / 0.0, ymax = 0.0 / 0.0;
  // Per series: every k-th point beyond this many; highlighted points are always drawn.
  size_t max_points = 2000;
};

// Options with a title and axis labels, and the x range (NaN: from the data).
SvgPlotOptions SvgAxes(const std::string& title, const std::string& xlabel,
                       const std::string& ylabel, double xmin = 0.0 / 0.0, double xmax = 0.0 / 0.0);

// Escapes &, <, >, " for text and attributes.
std::string XmlEscape(const std::string& text);

std::string RenderSvgPlot(const std::vector<SvgSeries>& series, const SvgPlotOptions& options);

// The head of a self-contained HTML report (the reports' one style sheet) up to and including
// <body>, with `title` escaped.
std::string HtmlReportHead(const std::string& title);

// A number for a report: printf's `format`, or "n/a" when not finite.
std::string ReportNumber(double v, const char* format = "%.6g");

}  // namespace eocal

#endif  // EOCAL_SVG_PLOT_H_
