// The observations CSV reader (conventions.md, "Observations CSV").
//
// One header line of column names, then one observation per line; `#` lines and blank lines are
// ignored; columns matched by name in any order. Required: gimbal_az_deg, gimbal_el_deg and one
// reference form: local (ref_az_deg, ref_el_deg, optional ref_range_m; without a range the
// reference is a direction to a target at infinity) or geodetic (ref_lat_deg, ref_lon_deg,
// ref_h_m: WGS84, ellipsoidal height, which needs the station). Optional: id, gimbal_range_m,
// weight. Unknown columns are ignored with a warning.
//
// A malformed file is rejected as a whole: eocal::Error with the file, the line and the column.
#ifndef EOCAL_CSV_READER_H_
#define EOCAL_CSV_READER_H_

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "eocal/angles.h"
#include "eocal/geodetic.h"
#include "eocal/observations.h"

namespace eocal {

struct CsvReadOptions {
  // The convention of every azimuth in the file (gimbal and reference).
  AzimuthConvention convention = AzimuthConvention::kNorthClockwise;
  // The station, needed for geodetic references (WGS84, ellipsoidal height). With local
  // references it, or a refraction_k, is an error (it would have no effect).
  std::optional<GeodeticPosition> station;
  // Lines longer than this (bytes) are rejected as not being observation lines.
  size_t max_line_bytes = 1 << 16;
  // Terrestrial refraction coefficient k for geodetic references (0 = off). The reference
  // elevation is raised by k * D / (2 R_earth) (radians) for a target at horizontal distance D.
  double refraction_k = 0.0;
  // Called now and then (every 65536 lines) with the fraction of the text read, for a progress
  // indication on large files. May be empty.
  std::function<void(double fraction)> progress;
  // Threads for files over 4 MiB (1 or 2: the text is split at a line end).
  int num_threads = 1;
};

struct CsvReadSummary {
  int num_lines = 0;                  // lines in the file
  int num_observations = 0;           // observation lines read
  bool geodetic = false;              // references were WGS84 positions
  std::vector<std::string> warnings;  // e.g. ignored columns
};

// Reads and validates the file at `path`. Throws eocal::Error (file:line:column, what, how to fix).
ObservationSet ReadObservationsCsv(const std::string& path, const CsvReadOptions& options,
                                   CsvReadSummary* summary = nullptr);

// The same on text already in memory; `source_name` is used in messages.
ObservationSet ParseObservationsCsv(std::string_view text, const std::string& source_name,
                                    const CsvReadOptions& options,
                                    CsvReadSummary* summary = nullptr);

// The default limit of an input file read: 2 GiB (a CSV of about 25 million observations).
inline constexpr size_t kDefaultMaxInputBytes = size_t{2} << 30;

}  // namespace eocal

#endif  // EOCAL_CSV_READER_H_
