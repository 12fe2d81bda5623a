// The calibration record: everything `eocal calibrate` knows about a fit, as typed C++. The JSON
// document (calibration_json.h) and the HTML report (report.h) are made from it at the edges.
#ifndef EOCAL_CALIBRATION_RECORD_H_
#define EOCAL_CALIBRATION_RECORD_H_

#include <Eigen/Core>
#include <array>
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

// The joint refinement's account of itself (method ceres).
struct RefinementRecord {
  std::string loss;           // LossTypeName()
  double sigma_arcsec = 0.0;  // a priori sigma of an angle reading
  double sigma_range = 0.0;   // a priori sigma of a laser range (length unit)
  bool converged = false;
  std::string termination;
  std::string initial_guess;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
  int num_residuals = 0;
  int redundancy = 0;
  double variance_factor = 1.0;
  GlobalTest global_test;
  // Baarda's w-test of the final least-squares fit and its reliability (RefineSummary).
  bool w_tested = false;
  WTestCritical w_test;
  int num_rejected = 0;
  int num_beyond_critical = 0;
  double min_redundancy = 0.0;
  double max_mdb_arcsec = 0.0;
  double max_bnr = 0.0;
  std::array<double, kNumParameters> max_parameter_effect{};  // RefineSummary's
  int num_outliers = 0;
  int num_masked = 0;
  double seconds = 0.0;
  std::vector<double> iteration_costs;
  std::vector<std::string> warnings;
  struct Correlation {
    std::string a, b;  // parameter names
    double value = 0.0;
  };
  std::vector<Correlation> strong_correlations;  // |r| > 0.9
  std::optional<double> population_sd_arcsec;
  std::vector<std::pair<std::string, double>> phase_seconds;  // phase name, wall seconds
  IdentifiabilityRecord identifiability;
  // Correlations of the 7 parameters; NaN where a parameter is not determined.
  ParameterMatrix correlation = ParameterMatrix::Constant(std::numeric_limits<double>::quiet_NaN());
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
  std::optional<PaperFlowRecord> paper_flow;
  std::optional<RefinementRecord> refinement;
  // The refinement's cross-validation (CalibrateOptions::cross_validate_folds).
  std::optional<CrossValidationResult> cross_validation;
  // The automatic term selection (CalibrateOptions::select_terms).
  std::optional<TermSelection> term_selection;
  // The effective options of the run that made it (calibrate_options.h: name and value as text,
  // in the table's order; the options that change the result only). Empty when unknown (a record
  // made from a calibration alone, or a file written before eocal 0.2.1).
  std::vector<std::pair<std::string, std::string>> options;
};

// The terms of a calibration without sigmas ("no covariance"): every axis and range term, for a
// record made from a calibration alone.
std::vector<TermEstimate> TermsOfCalibration(const Calibration& calibration);

}  // namespace eocal

#endif  // EOCAL_CALIBRATION_RECORD_H_
