// The calibration JSON document (conventions.md, "Calibration JSON"): writing (atomically) and
// reading back, with errors that give the file, the line and the column. The JSON library is a
// private dependency: the record is typed C++ (calibration_record.h).
#ifndef EOCAL_CALIBRATION_JSON_H_
#define EOCAL_CALIBRATION_JSON_H_

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "eocal/calibrate_options.h"
#include "eocal/calibration_record.h"

namespace eocal {

// The document as pretty-printed JSON text (2-space indent, a final newline). Sets
// "eocal_version" to this library's version.
std::string FormatCalibrationJson(const CalibrationRecord& record);

// The same text handed to `sink` in pieces, the residuals streamed (no document of a million
// objects is built): byte for byte FormatCalibrationJson(). Without `with_residuals` the
// document's "residuals" is [] (they go elsewhere, e.g. StreamResidualsCsv()). The residuals are
// formatted on up to `num_threads` threads (the text is the same); `sink` is called in order, on
// the calling thread.
void StreamCalibrationJson(const CalibrationRecord& record,
                           const std::function<void(std::string_view)>& sink,
                           bool with_residuals = true, int num_threads = 1);

// The residuals as CSV (id,az_deg,el_deg,range,outlier,masked; the JSON's keys and numbers),
// streamed to `sink` (formatted on up to `num_threads` threads, sunk in order).
void StreamResidualsCsv(const CalibrationRecord& record,
                        const std::function<void(std::string_view)>& sink, int num_threads = 1);

// Writes FormatCalibrationJson(record), atomically (atomic_file.h).
void WriteCalibrationJson(const std::string& path, const CalibrationRecord& record);

// Reads a calibration JSON file (with its residuals and the refinement's verdict and counts, when
// present); syntax errors are reported with line and column. Throws
// eocal::Error naming the file and the offending key when a key is missing or has the wrong type,
// the rotation is not orthonormal, or the convention is unknown.
CalibrationRecord ReadCalibrationJson(const std::string& path);
// The same on text in memory.
CalibrationRecord ParseCalibrationJson(const std::string& text, const std::string& source);

// Reads the calibration JSON that option `initial` names (options->initial_path) into
// options->refine.initial_calibration; nothing when it names none. Throws eocal::Error as
// ReadCalibrationJson().
void ReadInitialCalibration(CalibrateOptions* options);

}  // namespace eocal

#endif  // EOCAL_CALIBRATION_JSON_H_
