#include "eocal/csv_writer.h"

#include <cstdio>

#include "eocal/output_files.h"
#include "io/csv_lexer.h"

namespace eocal {

std::string FormatObservationsCsv(const ObservationSet& set, const CsvWriteOptions& options) {
  std::string out;
  if (!options.comment.empty()) {
    size_t start = 0;
    while (start <= options.comment.size()) {
      size_t nl = options.comment.find('\n', start);
      if (nl == std::string::npos) nl = options.comment.size();
      out += "# " + options.comment.substr(start, nl - start) + "\n";
      start = nl + 1;
    }
  }
  const bool ranges = set.AnyHasGimbalRange();
  const bool geodetic = options.geodetic_frame != nullptr;
  out += "id,gimbal_az_deg,gimbal_el_deg";
  if (ranges) out += ",gimbal_range_m";
  out += geodetic ? ",ref_lat_deg,ref_lon_deg,ref_h_m" : ",ref_az_deg,ref_el_deg,ref_range_m";
  bool any_face2 = false;
  for (const Observation& o : set.observations) any_face2 = any_face2 || o.face == 2;
  out += any_face2 ? ",weight,face" : ",weight";
  const bool sigmas = set.HasReferenceSigma();
  const bool hv = sigmas && !set.reference_sigma_vertical.empty();
  out += !sigmas ? "\n" : hv ? ",ref_sigma_h_m,ref_sigma_v_m\n" : ",ref_sigma_m\n";
  char buf[512];
  out.reserve(out.size() + set.observations.size() * 120);
  for (int i = 0; i < set.size(); ++i) {
    const Observation& o = set.observations[i];
    out += internal::QuoteField(set.id(i));
    std::snprintf(buf, sizeof(buf), ",%.10f,%.10f", o.gimbal_az_deg, o.gimbal_el_deg);
    out += buf;
    if (ranges) {
      if (o.has_gimbal_range()) {
        std::snprintf(buf, sizeof(buf), ",%.6f", o.gimbal_range);
        out += buf;
      } else {
        out += ",";
      }
    }
    if (geodetic) {
      const GeodeticPosition g = options.geodetic_frame->GeodeticFromLocal(o.target_in_local);
      std::snprintf(buf, sizeof(buf), ",%.11f,%.11f,%.6f", g.lat_deg, g.lon_deg, g.h_m);
    } else {
      const AzEl azel = AzElFromVector(o.target_in_local, set.convention);
      if (o.reference_is_direction) {
        std::snprintf(buf, sizeof(buf), ",%.10f,%.10f,", azel.az_deg, azel.el_deg);
      } else {
        std::snprintf(buf, sizeof(buf), ",%.10f,%.10f,%.6f", azel.az_deg, azel.el_deg,
                      o.target_in_local.norm());
      }
    }
    out += buf;
    if (any_face2) {
      std::snprintf(buf, sizeof(buf), ",%.10g,%d", o.weight, o.face);
    } else {
      std::snprintf(buf, sizeof(buf), ",%.10g", o.weight);
    }
    out += buf;
    if (sigmas && o.reference_is_direction) {
      out += hv ? ",," : ",";  // a direction's cells are empty
    } else if (sigmas) {
      std::snprintf(buf, sizeof(buf), ",%.10g", set.reference_sigma_of(i));
      out += buf;
      if (hv) {
        std::snprintf(buf, sizeof(buf), ",%.10g", set.reference_sigma_vertical_of(i));
        out += buf;
      }
    }
    out += '\n';
  }
  return out;
}

void WriteObservationsCsv(const std::string& path, const ObservationSet& set,
                          const CsvWriteOptions& options) {
  WriteFileAtomically(path, FormatObservationsCsv(set, options));
}

}  // namespace eocal
