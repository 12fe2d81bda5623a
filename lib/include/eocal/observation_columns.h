// Observations from column arrays (one value per observation in each column), as the CSV's
// columns (conventions.md): what the Python module's eocal.Observations() and analysis tools
// holding arrays call. The values go through the same conversions and limits as the CSV reader,
// so that arrays and a file of the same numbers give the same set.
#ifndef EOCAL_OBSERVATION_COLUMNS_H_
#define EOCAL_OBSERVATION_COLUMNS_H_

#include <optional>
#include <string>
#include <vector>

#include "eocal/geodetic.h"
#include "eocal/observations.h"
#include "eocal/types.h"

namespace eocal {

// Each column is empty when absent, or holds one value per observation. NaN in gimbal_range_m,
// ref_range_m or ref_sigma_m is a missing value (an empty CSV cell: no laser range; a direction
// reference).
struct ObservationColumns {
  std::vector<std::string> id;
  std::vector<double> gimbal_az_deg, gimbal_el_deg;  // required
  std::vector<double> gimbal_range_m;
  // One reference form: local (ref_az_deg, ref_el_deg, optional ref_range_m) or WGS84
  // (ref_lat_deg, ref_lon_deg, ref_h_m; needs the station).
  std::vector<double> ref_az_deg, ref_el_deg, ref_range_m;
  std::vector<double> ref_lat_deg, ref_lon_deg, ref_h_m;
  std::vector<double> weight;  // >= 0; 0 masks
  // The survey sigma of each reference position, per axis (ObservationSet::reference_sigma);
  // NaN or 0: exact.
  std::vector<double> ref_sigma_m;
  // Or separate sigmas, per horizontal axis and vertical
  // (ObservationSet::reference_sigma_vertical), both or neither, not with ref_sigma_m.
  std::vector<double> ref_sigma_h_m, ref_sigma_v_m;
  std::vector<int> face;  // 1 or 2
};

struct ObservationColumnsOptions {
  AzimuthConvention convention = AzimuthConvention::kNorthClockwise;
  std::optional<GeodeticPosition> station;  // for WGS84 references
  double refraction_k = 0.0;                // as CsvReadOptions::refraction_k
  std::string source_name = "arrays";       // for messages
};

// Builds and validates the set. Throws eocal::Error naming the column and the 1-based row
// (SourceLocation::line is the row, column 0) for a wrong length or an invalid value, and for a
// missing or ambiguous reference form.
ObservationSet ObservationsFromColumns(const ObservationColumns& columns,
                                       const ObservationColumnsOptions& options);

}  // namespace eocal

#endif  // EOCAL_OBSERVATION_COLUMNS_H_
