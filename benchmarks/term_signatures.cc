// Writes docs/terms_signatures.svg: the signature of each axis term over the sky (polar plot,
// North up, East right, zenith at the centre): arrows of the pointing change (dA cos E, dE) that a
// 60 arcsec term causes at each encoder position. Usage: eocal_term_signatures [OUTPUT.svg]
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "eocal/calibration.h"

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "docs/terms_signatures.svg";
  struct Panel {
    const char* name;
    int term;  // AxisTerm, or -1: IA (yaw), -2: IE (d), -3: AN, -4: AW
  } panels[] = {{"CA (collimation)", eocal::kCA},
                {"NPAE", eocal::kNPAE},
                {"TF (tube flexure)", eocal::kTF},
                {"TX (cot E)", eocal::kTX},
                {"IA = yaw", -1},
                {"IE = pitch offset d", -2},
                {"AN = -roll", -3},
                {"AW = -pitch", -4}};
  const double cell = 260, radius = 105, value = 60.0, scale = 0.6;  // 60" -> 36 px
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << 4 * cell << "\" height=\""
    << 2 * cell
    << "\" font-family=\"sans-serif\" font-size=\"12\"><rect width=\"100%\" height=\"100%\" "
       "fill=\"white\"/>"
    << "<defs><marker id=\"a\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"5\" "
       "markerHeight=\"5\" "
       "orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#1f77b4\"/></marker></defs>";
  for (int p = 0; p < 8; ++p) {
    const double cx = cell * (p % 4) + cell / 2, cy = cell * (p / 4) + cell / 2 + 8;
    s << "<text x=\"" << cx << "\" y=\"" << cy - radius - 14
      << "\" text-anchor=\"middle\" font-weight=\"bold\">" << panels[p].name << "</text>";
    for (double el : {0.0, 30.0, 60.0})
      s << "<circle cx=\"" << cx << "\" cy=\"" << cy << "\" r=\"" << radius * (90 - el) / 90
        << "\" fill=\"none\" stroke=\"#ddd\"/>";
    s << "<text x=\"" << cx << "\" y=\"" << cy - radius - 2
      << "\" text-anchor=\"middle\" font-size=\"10\">N</text>";
    eocal::Calibration base, with;
    with = base;
    const double v_deg = value / 3600.0;
    switch (panels[p].term) {
      case -1:
        with = eocal::Calibration::FromParameters({0, 0, v_deg}, Eigen::Vector3d::Zero(), 0,
                                                  base.convention);
        break;
      case -2:
        with.pitch_offset_deg = v_deg;
        break;
      case -3:
        with = eocal::Calibration::FromParameters({-v_deg, 0, 0}, Eigen::Vector3d::Zero(), 0,
                                                  base.convention);
        break;
      case -4:
        with = eocal::Calibration::FromParameters({0, -v_deg, 0}, Eigen::Vector3d::Zero(), 0,
                                                  base.convention);
        break;
      default:
        with.terms.arcsec[panels[p].term] = value;
    }
    for (double el = 10.0; el <= 80.0; el += 14.0) {
      for (double az = 0.0; az < 360.0; az += 30.0) {
        const eocal::AzEl a =
            eocal::AzElFromVector(eocal::DirectionInLocal(base, az, el), base.convention);
        const eocal::AzEl b =
            eocal::AzElFromVector(eocal::DirectionInLocal(with, az, el), base.convention);
        const double da =
            eocal::WrapDeg180(b.az_deg - a.az_deg) * std::cos(eocal::DegToRad(a.el_deg)) * 3600;
        const double de = (b.el_deg - a.el_deg) * 3600;
        const double r = radius * (90 - a.el_deg) / 90, t = eocal::DegToRad(a.az_deg);
        const double x = cx + r * std::sin(t), y = cy - r * std::cos(t);
        // Screen directions of increasing azimuth (clockwise) and elevation (towards the centre).
        double ex = std::cos(t) * da - std::sin(t) * de, ey = std::sin(t) * da + std::cos(t) * de;
        // Arrows longer than 45 px (TX near the horizon) are clipped to 45 px.
        const double len = std::hypot(ex, ey) * scale;
        if (len > 45.0) ex *= 45.0 / len, ey *= 45.0 / len;
        s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"1.2\" fill=\"#1f77b4\"/>";
        if (std::hypot(ex, ey) * scale > 0.5)
          s << "<line x1=\"" << x << "\" y1=\"" << y << "\" x2=\"" << x + ex * scale << "\" y2=\""
            << y + ey * scale << "\" stroke=\"#1f77b4\" marker-end=\"url(#a)\"/>";
      }
    }
  }
  s << "<text x=\"8\" y=\"" << 2 * cell - 6
    << "\" font-size=\"11\">Each panel: the pointing change caused by a +60 arcsec "
       "term (36 px = 60\", clipped at 45 px), north_cw, zenith at the centre, horizon at the "
       "rim.</text></svg>\n";
  std::ofstream(path) << s.str();
  std::printf("wrote %s\n", path.c_str());
  return 0;
}
