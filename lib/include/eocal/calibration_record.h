// The calibration record: everything `eocal calibrate` knows about a fit, as typed C++. The JSON
// document (calibration_json.h) and the HTML report (report.h) are made from it at the edges.
#ifndef EOCAL_CALIBRATION_RECORD_H_
#define EOCAL_CALIBRATION_RECORD_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/cross_validation.h"
#include "eocal/id_list.h"
#include "eocal/paper_flow.h"
#include "eocal/parameters.h"
#include "eocal/refine.h"
#include "eocal/residuals.h"
#include "eocal/statistics.h"
#include "eocal/term_selection.h"

namespace eocal {

using ParameterMatrix = Eigen::Matrix<double, kNumParameters, kNumParameters>;

// What the data determine (refine.h, docs/refinement.md "Identifiability").
struct IdentifiabilityRecord {
  bool determined = true;
  int rank = 0;
  int num_free_parameters = 0;
  std::vector<std::string> undetermined;                // one per undetermined combination
  std::vector<std::string> not_determined_in_practice;  // sigma beyond the practical bounds
};

// The joint refinement's account of itself (method ceres): the summary Refine() gave, embedded
// (a record read from a file holds what its JSON does: the verdict, the counts, the warnings, the
// identifiability, the solve), with the a priori model it was given and the correlation matrix.
struct RefinementRecord {
  std::string loss;           // LossTypeName()
  double sigma_arcsec = 0.0;  // a priori sigma of an angle reading
  double sigma_range = 0.0;   // a priori sigma of a laser range (length unit)
  RefineSummary summary;
  ParameterMatrix correlation = ParameterMatrix::Constant(std::numeric_limits<double>::quiet_NaN());
  // What the data determine, as the JSON's "identifiability" has it.
  IdentifiabilityRecord identifiability() const;
};

// The paper's flow (method paper).
struct PaperFlowRecord {
  bool converged = false;
  std::string message;
  bool diverged = false;
};

// Everything `eocal calibrate` writes. Keys of conventions.md plus additions documented in
// docs/formats.md.
struct CalibrationRecord {
  std::string eocal_version;  // of the program that wrote it ("" until written or read)
  std::string method;         // "svd", "paper", "ceres"
  Calibration calibration;
  std::string length_unit = "m";  // of T, RC and every length (ObservationSet::length_unit)
  // The verdict (docs/formats.md, "The verdict"): whether the calibration is a solution to use,
  // and if not, why (one reason each, with the fix). `eocal calibrate` exits with status 4 and
  // `eocal apply` refuses the file when it is not (unless --allow_unusable). A file without
  // "usable" is usable unless it records that its method did not converge.
  bool usable = true;
  std::vector<std::string> unusable_reasons;
  // The pointing error to expect at the survey's directions and ranges, arcsec on the sky: the
  // cross-validated RMS when it was run (a new reading's noise included), else the RMS of the
  // calibration's own uncertainty (its covariance) over the survey's targets; NaN without either.
  double predicted_pointing_arcsec = std::numeric_limits<double>::quiet_NaN();
  std::string predicted_pointing_source;  // "cross-validation", "covariance" or
  int num_observations = 0;
  double rms_az_deg = 0.0;
  double rms_el_deg = 0.0;
  double sky_rms_arcsec = 0.0;
  std::vector<PaperFlowPass> iterations;
  // One entry per parameter in ParameterIndex order; written only when has_sigma.
  bool has_sigma = false;
  std::array<ParameterSigma, kNumParameters> sigma;
  // Covariance of the 7 parameters (deg, deg, deg, len, len, len, deg units), when known.
  std::optional<ParameterMatrix> covariance;
  // Of the 7 parameters and the fitted terms (RefineResult::full_covariance), when known; the
  // JSON's "covariance_with_terms" when there are terms.
  std::optional<Eigen::MatrixXd> full_covariance;
  std::vector<std::string> full_covariance_names;
  std::vector<ObservationResidual> residuals;
  // The ids of the residuals' observations, in one buffer: that of residuals[i] is
  // residual_id(i) ("" when none; the list may be shorter than the residuals).
  IdList residual_ids;
  std::string_view residual_id(size_t i) const {
    return i < residual_ids.size() ? residual_ids[i] : std::string_view();
  }
  // Every fitted axis and range term (Term order), value and sigma in its unit; the values equal
  // those in `calibration`.
  std::vector<TermEstimate> terms;
  // Of a record read from a TPOINT term list: its names (IA IE AN AW included) in the list's
  // order and spelling with their marks (' ', '&' chosen by fauto, '=' held), so that the list is
  // written back as read. Empty otherwise.
  std::vector<std::pair<std::string, char>> tpoint_order;
  std::optional<PaperFlowRecord> paper_flow;
  std::optional<RefinementRecord> refinement;
  // The refinement's cross-validation (CalibrateOptions::cross_validate_folds).
  std::optional<CrossValidationResult> cross_validation;
  // The automatic term selection (CalibrateOptions::select_terms).
  std::optional<TermSelection> term_selection;
  // What a batch's result depends on besides the options (eocal batch writes it; docs/batch.md,
  // "Up to date"): the observation file, its size and content hash, and the reading options.
  struct InputIdentity {
    std::string path;
    uint64_t size = 0;
    std::string fnv1a64;  // FNV-1a 64 of the file's bytes, 16 hexadecimal digits
    std::vector<std::pair<std::string, std::string>> read_options;  // name, value as text
  };
  std::optional<InputIdentity> input;
  // The effective options of the run that made it (calibrate_options.h: name and value as text,
  // in the table's order; the options that change the result only). Empty when unknown (a record
  // made from a calibration alone, or a file written before eocal 0.2.1).
  std::vector<std::pair<std::string, std::string>> options;
};

// What the predicted pointing error of `record` is, for people (the terminal and the report):
// "cross-validated, a new reading's noise included" or "the calibration's own uncertainty, from
// its covariance at the survey's targets".
std::string PredictedPointingSourceText(const CalibrationRecord& record);

// The terms of a calibration without sigmas ("no covariance"): every axis and range term, for a
// record made from a calibration alone.
std::vector<TermEstimate> TermsOfCalibration(const Calibration& calibration);

}  // namespace eocal

#endif  // EOCAL_CALIBRATION_RECORD_H_
