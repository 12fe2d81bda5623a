// TPOINT INDAT pointing files (alt-az): star positions and encoder readings, read as observations
// whose references are directions (stars at infinity), in the north_cw convention.
//
// Format: a caption line; option records starting with ':' (e.g. ': ALTAZ'); '!' comment lines;
// one run-parameter line (latitude d m s, ...); then per star `A_obs E_obs A_raw E_raw [more]`
// in degrees, an optional comment after ';'; 'END' ends the data.
#ifndef EOCAL_TPOINT_H_
#define EOCAL_TPOINT_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/calibration_record.h"
#include "eocal/observations.h"

namespace eocal {

struct TpointReadOptions {
  // Azimuths in the file count from South (S = 0, E = 90, as some sites write them): converted to
  // north_cw by A = 180 - A_file.
  bool south_zero_azimuth = false;
};

struct TpointData {
  std::string caption;
  double latitude_deg = 0.0;  // from the run-parameter line (0 when absent)
  ObservationSet observations;
  // TPOINT's star number of each observation, the [NNNN] of its comment (0 when it has none).
  std::vector<int> star_numbers;
};

// TPOINT's IA, IE, AN, AW (arcsec, north_cw) of a calibration: IA = yaw, IE = d, and the tilt of
// the azimuth axis R (0, 0, 1) in the local frame, AN = asin(North component), AW = -asin(East
// component) (TPOINT: AN tilts the axis towards North, AW towards West).
struct TpointIndexAndTilt {
  double ia_arcsec = 0, ie_arcsec = 0, an_arcsec = 0, aw_arcsec = 0;
};
TpointIndexAndTilt TpointIndexAndTiltOf(const Calibration& calibration);

// The calibration with TPOINT's IA, IE, AN, AW (arcsec, north_cw; the inverse of
// TpointIndexAndTiltOf()) and the given axis terms; no translation.
Calibration CalibrationFromTpoint(const TpointIndexAndTilt& index_and_tilt, const AxisTerms& terms);

// A TPOINT-style term list (TPOINT's .mod files, byte for byte in its layout):
//   CAPTION [azimuth S=0, E=90]
//   T   N  SKY_RMS    0.000   0.0000     (N: the stars used, masked and rejected ones left out)
//     IA   value  sigma        (arcsec; IA IE AN AW, then the fitted terms)
//   & HASA2  value  sigma      ('&': chosen by the automatic selection, TPOINT's fauto)
//    =IE     value             ('=': held fixed, no sigma)
//   END
// The values are in the azimuth convention of the data they were fitted to: north_cw (N=0, E=90),
// or, for a TPOINT file read with south_zero_azimuth, S=0, E=90, where IA, CA, NPAE and AN have
// the opposite signs; the caption then ends with the marker " [azimuth S=0, E=90]", by which
// ParseTpointTermList() sets south_zero. Sigmas are TPOINT's (sqrt(diag((J^T J)^-1)) x sky RMS,
// docs/terms.md); absent ones (not determined) are written as 0. Unknown terms are an error.
struct TpointTermList {
  std::string caption;
  int num_observations = 0;
  double sky_rms_arcsec = 0.0;
  std::vector<std::pair<std::string, std::pair<double, double>>> terms;  // name -> (value, sigma)
  // Per term (empty: none): TPOINT's prefix, ' ' none, '&' chosen by its automatic fit (fauto),
  // '=' held fixed at its value (written without a sigma).
  std::vector<char> marks;
  bool south_zero = false;  // the values are in the S=0, E=90 azimuth convention
  char MarkOf(size_t k) const { return k < marks.size() ? marks[k] : ' '; }
};

// The term list of a calibration record: IA IE AN AW (from yaw, d, roll, pitch), then its fitted
// terms, in TPOINT's convention `south_zero` or north_cw, with TPOINT's sigmas: eocal's sigma x
// sqrt(redundancy / N) (angle-only fits; docs/terms.md).
TpointTermList TermListOfRecord(const CalibrationRecord& record, const std::string& caption,
                                bool south_zero);
// Eocal's sigma -> TPOINT's sigma factor of a record: sqrt(redundancy / observations in the fit).
double TpointSigmaFactor(const CalibrationRecord& record);
std::string FormatTpointTermList(const TpointTermList& list);
TpointTermList ParseTpointTermList(std::string_view text, const std::string& source_name);
// A calibration record from a term list: the calibration (CalibrationFromTermList()), its terms
// with their sigmas, and a covariance of the 7 parameters from the sigmas of IA (yaw), IE (d),
// AN (roll), AW (pitch) to first order (uncorrelated; the translation held at 0), so that
// `eocal apply` propagates them. The sigmas are TPOINT's.
CalibrationRecord RecordFromTermList(const TpointTermList& list, const std::string& source_name);
// The calibration a term list describes (IA, IE, AN, AW and CA, NPAE, TF, TX; TX10 is read as TX).
Calibration CalibrationFromTermList(const TpointTermList& list, const std::string& source_name);

// True when the text looks like an INDAT file rather than an observations CSV (no comma in the
// first data line, or an option record / END).
bool LooksLikeTpoint(std::string_view text);

// Throws eocal::Error with file:line:column for a malformed file.
TpointData ParseTpointIndat(std::string_view text, const std::string& source_name,
                            const TpointReadOptions& options);
TpointData ReadTpointIndat(const std::string& path, const TpointReadOptions& options);

}  // namespace eocal

#endif  // EOCAL_TPOINT_H_
