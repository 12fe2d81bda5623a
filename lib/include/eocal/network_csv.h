// The network adjustment's files (docs/bundle.md): the observations, targets and trackers CSVs it
// reads (and `eocal simulate --trackers` writes), and the adjusted targets CSV and network JSON it
// writes. Every column is known or an error; every error names the file, line and column.
#ifndef EOCAL_NETWORK_CSV_H_
#define EOCAL_NETWORK_CSV_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "eocal/geodetic.h"
#include "eocal/network.h"

namespace eocal {

// Reads the three files into a network. Positions are e_m, n_m, u_m in the site frame, or
// lat_deg, lon_deg, h_m (WGS84, ellipsoidal) with `site`, the site frame's origin (then each
// tracker's local frame is its own East-North-Up: NetworkTracker::local_from_site). Throws
// eocal::Error with file:line:column.
Network ReadNetwork(const std::string& observations_path, const std::string& targets_path,
                    const std::string& trackers_path,
                    const std::optional<GeodeticPosition>& site = std::nullopt);

// A network's CSV given as its text, named for messages (its path, or e.g. "observations
// (DataFrame)": the lines counted from its header, line 1).
struct NetworkCsv {
  std::string name, text;
};
NetworkCsv NetworkCsvFile(const std::string& path);  // the file's text (ReadFileToString())
// ReadNetwork() of three texts.
Network ReadNetwork(NetworkCsv observations, NetworkCsv targets, NetworkCsv trackers,
                    const std::optional<GeodeticPosition>& site = std::nullopt);

// One tracker's readings of the targets of a targets file (`eocal calibrate --targets`,
// shared_targets.h): the readings id,gimbal_az_deg,gimbal_el_deg[,gimbal_range_m,weight,face]
// (an optional tracker column names the tracker, one for every row), the targets as ReadNetwork()
// reads them, in the survey's local frame (East-North-Up about `station` for lat_deg, lon_deg,
// h_m; the tracker is at its origin). Throws eocal::Error with file:line:column.
Network ReadSurveyWithTargets(NetworkCsv readings, NetworkCsv targets,
                              const NetworkTracker& tracker,
                              const std::optional<GeodeticPosition>& station = std::nullopt);

// Writes the files of `eocal simulate --num_trackers` into `dir` (made when missing), together
// and never over an input (output_files.h): observations.csv, targets.csv, trackers.csv, and
// truth.json (`"format": "eocal-site-truth-1"`: each tracker's calibration JSON, each target's
// true position, and `outlier_lines`). Returns each file's name and path.
std::vector<std::pair<std::string, std::string>> WriteSimulatedSite(const SimulatedSite& site,
                                                                    const std::string& dir);
// The lines of observations.csv whose readings got a gross error (the header is line 1).
std::vector<int> OutlierLines(const SimulatedSite& site);

// The three input files of a network, as ReadNetwork() reads them back.
std::string FormatNetworkObservationsCsv(const Network& network);
std::string FormatNetworkTargetsCsv(const Network& network);
std::string FormatNetworkTrackersCsv(const Network& network);

// The adjusted targets: id, known, e_m, n_m, u_m, sigma_e_m, sigma_n_m, sigma_u_m, cov_en_m2,
// cov_eu_m2, cov_nu_m2, shift_e_m, shift_n_m, shift_u_m (known targets), w, redundancy,
// num_observations.
std::string FormatAdjustedTargetsCsv(const Network& network, const NetworkResult& result);

// Each reading's residual (NetworkResult::readings): tracker, id, az_residual_arcsec,
// el_residual_arcsec, range_residual_m (empty without a range), whitened_rms, w, redundancy,
// outlier, in_fit, mdb_arcsec, mdb_range_m, bnr (empty when not tested), in the observations'
// order; a masked reading's residuals are empty.
std::string FormatReadingResidualsCsv(const Network& network, const NetworkResult& result);

// Everything: the solve, the global test, each tracker's calibration and the trackers' joint
// covariance (7 per tracker, ParameterIndex order and units, then its terms; its rows named by
// tracker_covariance_names), each target's result.
std::string FormatNetworkJson(const Network& network, const NetworkResult& result);

// The trackers, calibrations and joint covariance of a network.json (FormatNetworkJson()).
NetworkCalibration ReadNetworkCalibration(const std::string& path);

// `eocal apply --network`: the readings CSV (tracker, id, gimbal_az_deg, gimbal_el_deg, optional
// gimbal_range_m), grouped by id, each group intersected (IntersectReadings()): the CSV id, e_m,
// n_m, u_m (site frame), sigma_e_m, sigma_n_m, sigma_u_m, cov_en_m2, cov_eu_m2, cov_nu_m2,
// num_readings, num_trackers, rms_sigmas; ids in the order of their first reading.
std::string IntersectReadingsCsv(const NetworkCalibration& network, const std::string& path);

}  // namespace eocal

#endif  // EOCAL_NETWORK_CSV_H_
