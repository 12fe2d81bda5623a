// Writes observations as the CSV that csv_reader.h reads (atomically).
#ifndef EOCAL_CSV_WRITER_H_
#define EOCAL_CSV_WRITER_H_

#include <string>

#include "eocal/geodetic.h"
#include "eocal/observations.h"

namespace eocal {

struct CsvWriteOptions {
  // When set, references are written as WGS84 (ref_lat_deg, ref_lon_deg, ref_h_m) relative to
  // this station; otherwise as local ref_az_deg, ref_el_deg, ref_range_m.
  const LocalGeodeticFrame* geodetic_frame = nullptr;
  // Comment lines written before the header (without the leading '#').
  std::string comment;
};

// The CSV text for `set` (angles in the set's convention, 10 decimals; ranges 6 decimals).
std::string FormatObservationsCsv(const ObservationSet& set, const CsvWriteOptions& options);

// Writes FormatObservationsCsv() to `path` atomically.
void WriteObservationsCsv(const std::string& path, const ObservationSet& set,
                          const CsvWriteOptions& options);

}  // namespace eocal

#endif  // EOCAL_CSV_WRITER_H_
