// The calibration JSON document (conventions.md, "Calibration JSON"): writing (atomically) and
// reading back, with errors that give the file, the line and the column.
#ifndef EOCAL_CALIBRATION_JSON_H_
#define EOCAL_CALIBRATION_JSON_H_

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/paper_flow.h"
#include "eocal/residuals.h"

namespace eocal {

// One parameter's one-sigma uncertainty, or the reason it has none.
struct ParameterSigma {
  std::optional<double> value;  // degrees for angles, the length unit for translations
  std::string reason;           // why value is empty (e.g. "not determined by the data")
};

// Everything `eocal calibrate` writes. Keys of conventions.md plus additions documented in
// docs/formats.md.
struct CalibrationRecord {
  std::string method;  // "svd", "paper", "ceres"
  Calibration calibration;
  int num_observations = 0;
  double rms_az_deg = 0.0;
  double rms_el_deg = 0.0;
  double sky_rms_arcsec = 0.0;
  std::vector<PaperFlowPass> iterations;
  // One entry per parameter in ParameterIndex order; written only when has_sigma.
  bool has_sigma = false;
  std::array<ParameterSigma, kNumParameters> sigma;
  // Covariance of the 7 parameters (deg, deg, deg, len, len, len, deg units), when known.
  std::optional<Eigen::Matrix<double, kNumParameters, kNumParameters>> covariance;
  std::vector<ObservationResidual> residuals;
  // Additional keys, appended as they are (e.g. "converged", "summary", "identifiability").
  nlohmann::ordered_json extra = nlohmann::ordered_json::object();
};

nlohmann::ordered_json CalibrationRecordToJson(const CalibrationRecord& record);

// Throws eocal::Error naming `source` and the offending key when a key is missing or has the
// wrong type, the rotation is not orthonormal, or the convention is unknown.
CalibrationRecord CalibrationRecordFromJson(const nlohmann::ordered_json& json,
                                            const std::string& source);

// Writes the record as pretty-printed JSON, atomically (atomic_file.h).
void WriteCalibrationJson(const std::string& path, const CalibrationRecord& record);

// Reads a calibration JSON file; syntax errors are reported with line and column.
CalibrationRecord ReadCalibrationJson(const std::string& path);
// The same on text in memory.
CalibrationRecord ParseCalibrationJson(const std::string& text, const std::string& source);

}  // namespace eocal

#endif  // EOCAL_CALIBRATION_JSON_H_
