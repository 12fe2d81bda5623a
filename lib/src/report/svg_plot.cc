#include "report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace eocal {
namespace {

std::string Num(double v, const char* fmt = "%g") {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

double TickStep(double span) {
  if (!(span > 0)) return 1.0;
  const double raw = span / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

}  // namespace

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {

void DrawShape(const std::string& shape, double cx, double cy, double r, const char* color,
               std::ostringstream& s) {
  if (shape == "square") {
    s << "<rect x=\"" << cx - r << "\" y=\"" << cy - r << "\" width=\"" << 2 * r << "\" height=\""
      << 2 * r << "\" fill=\"" << color << "\" fill-opacity=\"0.85\"/>";
  } else if (shape == "diamond") {
    s << "<path d=\"M" << cx << "," << cy - r << " L" << cx + r << "," << cy << " L" << cx << ","
      << cy + r << " L" << cx - r << "," << cy << " z\" fill=\"" << color
      << "\" fill-opacity=\"0.85\"/>";
  } else {
    s << "<circle cx=\"" << cx << "\" cy=\"" << cy << "\" r=\"" << r << "\" fill=\"" << color
      << "\" fill-opacity=\"0.7\"/>";
  }
}

// The points of a series: every step-th, and every highlighted one (in red); a point beyond the y
// range is drawn at the edge as a triangle pointing out.
template <typename Tx, typename Ty, typename Sx, typename Sy>
void DrawMarkers(const SvgSeries& ser, size_t step, Tx tx, Ty ty, Sx sx, Sy sy, double ymin,
                 double ymax, std::ostringstream& s) {
  const size_t n = std::min(ser.x.size(), ser.y.size());
  for (size_t i = 0; i < n; ++i) {
    const bool hl = i < ser.highlight.size() && ser.highlight[i];
    if (i % step != 0 && !hl) continue;
    const double x = tx(ser.x[i]), y = ty(ser.y[i]);
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    const char* color = hl ? "#d62728" : ser.color.c_str();
    if (i < ser.y_error.size() && std::isfinite(ser.y_error[i])) {
      const double lo = std::max(ymin, y - ser.y_error[i]), hi = std::min(ymax, y + ser.y_error[i]);
      if (lo < hi)
        s << "<line x1=\"" << sx(x) << "\" y1=\"" << sy(lo) << "\" x2=\"" << sx(x) << "\" y2=\""
          << sy(hi) << "\" stroke=\"" << color << "\" stroke-opacity=\"0.6\"/>";
    }
    if (y > ymax || y < ymin) {
      const double cx = sx(x), cy = sy(y > ymax ? ymax : ymin), d = y > ymax ? -5 : 5;
      s << "<path d=\"M" << cx - 4 << "," << cy << " L" << cx + 4 << "," << cy << " L" << cx << ","
        << cy + d << " z\" fill=\"" << color << "\"/>";
      continue;
    }
    DrawShape(ser.marker, sx(x), sy(y), ser.marker_size > 0 ? ser.marker_size : (hl ? 3 : 2), color,
              s);
  }
}

}  // namespace

SvgPlotOptions SvgAxes(const std::string& title, const std::string& xlabel,
                       const std::string& ylabel, double xmin, double xmax) {
  SvgPlotOptions options;
  options.title = title;
  options.xlabel = xlabel;
  options.ylabel = ylabel;
  options.xmin = xmin;
  options.xmax = xmax;
  return options;
}

std::string RenderSvgPlot(const std::vector<SvgSeries>& series, const SvgPlotOptions& o) {
  const double w = o.width, h = o.height, l = 62, r = 12 + o.legend_width, t = 28, b = 42;
  auto tx = [&](double x) { return o.log_x ? std::log10(x) : x; };
  auto ty = [&](double y) { return o.log_y ? std::log10(y) : y; };
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const SvgSeries& s : series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double x = tx(s.x[i]), y = ty(s.y[i]);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      const double e = !o.log_y && i < s.y_error.size() && std::isfinite(s.y_error[i])
                           ? std::abs(s.y_error[i])
                           : 0.0;
      xmin = std::min(xmin, x), xmax = std::max(xmax, x);
      ymin = std::min(ymin, y - e), ymax = std::max(ymax, y + e);
    }
  }
  if (std::isfinite(o.xmin)) xmin = tx(o.xmin);
  if (std::isfinite(o.xmax)) xmax = tx(o.xmax);
  if (std::isfinite(o.ymin)) ymin = ty(o.ymin);
  if (std::isfinite(o.ymax)) ymax = ty(o.ymax);
  if (xmin > xmax) xmin = 0, xmax = 1;
  if (ymin > ymax) ymin = -1, ymax = 1;
  if (xmax - xmin < 1e-12) xmin -= 1, xmax += 1;
  if (ymax - ymin < 1e-12) ymin -= 1, ymax += 1;
  if (!std::isfinite(o.ymin) || !std::isfinite(o.ymax)) {
    const double pad = 0.05 * (ymax - ymin);
    ymin -= pad, ymax += pad;
  }
  auto sx = [&](double x) { return l + (x - xmin) / (xmax - xmin) * (w - l - r); };
  auto sy = [&](double y) { return h - b - (y - ymin) / (ymax - ymin) * (h - t - b); };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
    << "\" viewBox=\"0 0 " << w << " " << h
    << "\" class=\"plot\" font-family=\"sans-serif\" font-size=\"11\">";
  s << "<rect x=\"0\" y=\"0\" width=\"" << w << "\" height=\"" << h << "\" fill=\"white\"/>";
  s << "<text x=\"" << w / 2
    << "\" y=\"16\" text-anchor=\"middle\" font-weight=\"bold\" font-size=\"13\">"
    << XmlEscape(o.title) << "</text>";
  s << "<rect x=\"" << l << "\" y=\"" << t << "\" width=\"" << w - l - r << "\" height=\""
    << h - t - b << "\" fill=\"none\" stroke=\"#888\"/>";
  const double xs =
      o.log_x ? std::max(1.0, std::round(TickStep(xmax - xmin))) : TickStep(xmax - xmin);
  const double ys =
      o.log_y ? std::max(1.0, std::round(TickStep(ymax - ymin))) : TickStep(ymax - ymin);
  for (double x = std::ceil(xmin / xs) * xs; x <= xmax + 1e-9; x += xs) {
    const std::string label =
        o.log_x ? Num(std::pow(10.0, x), "%g") : Num(std::abs(x) < 1e-12 * xs ? 0.0 : x);
    s << "<line x1=\"" << sx(x) << "\" y1=\"" << t << "\" x2=\"" << sx(x) << "\" y2=\"" << h - b + 4
      << "\" stroke=\"#eee\"/><text x=\"" << sx(x) << "\" y=\"" << h - b + 16
      << "\" text-anchor=\"middle\">" << label << "</text>";
  }
  std::vector<double> yticks;
  for (double y = std::ceil(ymin / ys) * ys; y <= ymax + 1e-9; y += ys) yticks.push_back(y);
  // A log axis spanning few decades also gets labels at 2 and 5 times each decade.
  if (o.log_y && ymax - ymin < 3.0)
    for (double d = std::floor(ymin); d <= ymax; d += 1.0)
      for (double m : {2.0, 5.0})
        if (d + std::log10(m) >= ymin && d + std::log10(m) <= ymax)
          yticks.push_back(d + std::log10(m));
  for (double y : yticks) {
    const std::string label =
        o.log_y ? Num(std::pow(10.0, y), "%g") : Num(std::abs(y) < 1e-12 * ys ? 0.0 : y);
    s << "<line x1=\"" << l - 4 << "\" y1=\"" << sy(y) << "\" x2=\"" << w - r << "\" y2=\"" << sy(y)
      << "\" stroke=\"#eee\"/><text x=\"" << l - 6 << "\" y=\"" << sy(y) + 4
      << "\" text-anchor=\"end\">" << label << "</text>";
  }
  s << "<text x=\"" << (l + w - r) / 2 << "\" y=\"" << h - 6 << "\" text-anchor=\"middle\">"
    << XmlEscape(o.xlabel) << "</text>";
  s << "<text x=\"14\" y=\"" << (t + h - b) / 2
    << "\" text-anchor=\"middle\" transform=\"rotate(-90 14 " << (t + h - b) / 2 << ")\">"
    << XmlEscape(o.ylabel) << "</text>";
  int legend_row = 0;
  for (const SvgSeries& ser : series) {
    const size_t n = std::min(ser.x.size(), ser.y.size());
    const size_t step = std::max<size_t>(1, n / std::max<size_t>(1, o.max_points));
    if (ser.line && n > 1) {
      s << "<polyline fill=\"none\" stroke=\"" << ser.color << "\" stroke-width=\"1.5\""
        << (ser.dashed ? " stroke-dasharray=\"5,3\"" : "") << " points=\"";
      for (size_t i = 0; i < n; i += step) {
        const double x = tx(ser.x[i]), y = ty(ser.y[i]);
        if (std::isfinite(x) && std::isfinite(y)) s << sx(x) << "," << sy(y) << " ";
      }
      s << "\"/>";
    }
    if (ser.markers) DrawMarkers(ser, step, tx, ty, sx, sy, ymin, ymax, s);
    if (!ser.name.empty()) {
      const double ly = t + 12 + 14 * legend_row++;
      const double lx = o.legend_width > 0 ? w - o.legend_width + 4 : l + 8;
      if (ser.line || !ser.markers) {
        s << "<line x1=\"" << lx << "\" y1=\"" << ly - 4 << "\" x2=\"" << lx + 18 << "\" y2=\""
          << ly - 4 << "\" stroke=\"" << ser.color << "\" stroke-width=\"2\""
          << (ser.dashed ? " stroke-dasharray=\"5,3\"" : "") << "/>";
      } else {
        DrawShape(ser.marker, lx + 9, ly - 4, ser.marker_size > 0 ? ser.marker_size : 3,
                  ser.color.c_str(), s);
      }
      s << "<text x=\"" << lx + 22 << "\" y=\"" << ly << "\">" << XmlEscape(ser.name) << "</text>";
    }
  }
  s << "</svg>";
  return s.str();
}

std::string HtmlReportHead(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/><title>" +
         XmlEscape(title) +
         "</title><style>"
         "body{font-family:sans-serif;margin:24px;color:#222;max-width:1400px}"
         "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:4px "
         "10px;text-align:right}"
         "th{background:#f4f4f4}td.l,th.l{text-align:left}.warn{color:#a33}"
         "svg.plot{margin:6px;border:1px solid #eee;font-size:11px}svg "
         "text.title{font-size:13px;font-weight:bold}"
         "svg text.small{font-size:10px;fill:#555}.grid{display:flex;flex-wrap:wrap}"
         "</style></head><body>\n";
}

std::string ReportNumber(double v, const char* format) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace eocal
