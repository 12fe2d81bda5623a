// Reading observations of any supported format from a file: what `eocal calibrate`, `eocal
// batch` and the Python module's read_observations() call. The format is detected in memory
// (the file is read once, so standard input and FIFOs work).
#ifndef EOCAL_READ_OBSERVATIONS_H_
#define EOCAL_READ_OBSERVATIONS_H_

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "eocal/csv_reader.h"
#include "eocal/geodetic.h"
#include "eocal/observations.h"
#include "eocal/types.h"

namespace eocal {

struct ReadObservationsOptions {
  ObservationFormat format = ObservationFormat::kAuto;  // types.h
  // CSV: the convention of every azimuth in the file. TPOINT files are north_cw: any other
  // convention is an error.
  AzimuthConvention convention = AzimuthConvention::kNorthClockwise;
  // CSV: the station (WGS84, ellipsoidal height), needed for geodetic references (an error
  // with local references or a TPOINT file, as is refraction_k).
  std::optional<GeodeticPosition> station;
  // CSV: terrestrial refraction coefficient of geodetic references (csv_reader.h).
  double refraction_k = 0.0;
  // TPOINT: azimuths count from South (S=0, E=90). An error for a CSV.
  bool tpoint_south_zero = false;
  // The name of the file's length unit (ObservationSet::length_unit): letters, at most 16.
  std::string length_unit = "m";
  // Ids of observations to mask (weight 0); an id that no observation has is an error.
  std::vector<std::string> exclude;
  size_t max_bytes = kDefaultMaxInputBytes;       // ReadFileToString()
  int num_threads = 1;                            // CSV parsing threads
  std::function<void(double fraction)> progress;  // CSV: fraction of the text read; may be empty
};

struct ReadObservationsSummary {
  ObservationFormat format = ObservationFormat::kCsv;  // the format read
  std::string tpoint_caption;                          // TPOINT: the caption line
  CsvReadSummary csv;                                  // CSV: lines, geodetic, warnings
  // The file was read and the reader was masking ReadObservationsOptions::exclude when it
  // threw: the error is one of those ids (no observation has it), not of the file.
  bool masking = false;
};

// Reads `path` ("-" is standard input). Throws eocal::Error with the file, line and column of
// malformed data, and for options that do not fit the format.
ObservationSet ReadObservations(const std::string& path, const ReadObservationsOptions& options,
                                ReadObservationsSummary* summary = nullptr);

// Masks (weight 0) every observation whose id is in `ids`; throws eocal::Error naming an id that
// no observation has.
// Throws eocal::Error unless `unit` is 1-16 letters (ReadObservationsOptions::length_unit).
void CheckLengthUnit(const std::string& unit);

void MaskObservationsById(const std::vector<std::string>& ids, ObservationSet* set);

}  // namespace eocal

#endif  // EOCAL_READ_OBSERVATIONS_H_
