// Survey planning (`eocal plan`, docs/planning.md): before going to the field, what a set of
// targets will determine. From the Fisher information of the refinement's measurement model at
// a nominal calibration: the predicted standard deviation of every parameter and term (the
// Cramér-Rao bound), the identifiability verdict, and the predicted pointing error of the
// calibrated tracker over the sky; and the best K targets of a candidate set (greedy optimal
// design on the worst predicted pointing error, or D-optimal).
#ifndef EOCAL_PLAN_H_
#define EOCAL_PLAN_H_

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/design.h"
#include "eocal/parameters.h"
#include "eocal/types.h"

namespace eocal {

// A candidate target: a position in the local frame (length unit) or a direction (unit vector,
// a star or a target at infinity).
struct PlanTarget {
  std::string id;
  Eigen::Vector3d target_in_local = Eigen::Vector3d::UnitY();
  bool is_direction = false;
};

enum class DesignCriterion {
  kWorstPointing,  // "worst_pointing": the largest predicted pointing error over the map
  kDOptimal,       // "d_optimal": the determinant of the parameters' covariance
};
const char* DesignCriterionName(DesignCriterion criterion);
bool ParseDesignCriterion(const std::string& name, DesignCriterion* criterion);

struct PlanOptions {
  MeasurementSigmas sigmas;  // design.h
  TermSet terms{};           // fitted besides the 7 parameters
  // The calibration at which the design is evaluated (its convention is the targets'); the
  // predictions barely depend on small installation errors.
  Calibration nominal;
  // The directions of the pointing-error map: azimuth steps over [0, 360), elevations from min
  // to max in steps (degrees); map_range > 0: targets at that range (length unit), 0: directions.
  double map_az_step_deg = 15.0;
  double map_el_min_deg = 0.0, map_el_max_deg = 80.0, map_el_step_deg = 10.0;
  double map_range = 0.0;
  DesignCriterion criterion = DesignCriterion::kWorstPointing;
  // The name of the length unit of the targets, ranges and sigmas (a label: the report's).
  std::string length_unit = "m";
  // Called by SelectTargets() after each selected target with (selected, to select); may be empty.
  std::function<void(int done, int total)> progress;

  bool IsValid(std::string* error) const;
};

// The predicted one-sigma of a parameter or term, in its unit (parameters.h: deg, length, arcsec,
// m, ppm), or the reason it has none.
struct PredictedSigma {
  std::string name;
  std::string unit;
  ParameterSigma sigma;
  // As the terminal and the report show it: angles in arcsec, lengths in `length_unit`, terms in
  // their own unit; the sigma in that unit (empty without one).
  std::string DisplayUnit(const std::string& length_unit) const;
  std::optional<double> DisplaySigma() const;
};

struct PointingPrediction {
  double az_deg = 0.0, el_deg = 0.0;
  double sigma_az_arcsec = 0.0;  // on the sky (dA cos E)
  double sigma_el_arcsec = 0.0;
  double sigma_arcsec = 0.0;  // sqrt of both
};

struct PlanResult {
  int num_targets = 0;
  int num_parameters = 0;
  int rank = 0;
  std::vector<std::string> undetermined;  // the combinations the targets do not determine
  std::vector<PredictedSigma> sigmas;     // the 7 parameters, then the terms
  std::vector<PointingPrediction> map;    // the pointing-error map (calibration uncertainty)
  double worst_pointing_arcsec = 0.0, rms_pointing_arcsec = 0.0;
  bool determined() const { return rank == num_parameters; }
};

// The predictions for observing every target once (both angles, and the laser range of a
// position when the sigmas use ranges). Throws eocal::Error for invalid options or no targets.
PlanResult PredictSurvey(const std::vector<PlanTarget>& targets, const PlanOptions& options);

// The indices of the best `k` targets of `candidates` by options.criterion, chosen greedily (each
// step adds the candidate that improves the criterion most; while the chosen set does not yet
// determine the parameters, a small ridge keeps the criterion finite).
std::vector<int> SelectTargets(const std::vector<PlanTarget>& candidates, int k,
                               const PlanOptions& options);

// Candidate generators: a sky grid of directions (every az_step over [0, 360), each elevation),
// and rings of ground targets (every az_step, each elevation and range).
std::vector<PlanTarget> SkyGridTargets(double az_step_deg, const std::vector<double>& el_deg,
                                       AzimuthConvention convention);
std::vector<PlanTarget> RingTargets(double az_step_deg, const std::vector<double>& el_deg,
                                    const std::vector<double>& ranges,
                                    AzimuthConvention convention);

// The median range of the candidates (the map range that shows the pointing error where the
// survey's targets are), or 0 when any is a direction.
double MedianRangeOf(const std::vector<PlanTarget>& candidates);

// Reads candidate targets from a CSV: columns id (optional) and ref_az_deg, ref_el_deg with an
// optional ref_range_m (empty: a direction), or target_east_m, target_north_m, target_up_m.
// Throws eocal::Error with file, line and column.
std::vector<PlanTarget> ReadPlanTargets(const std::string& path, AzimuthConvention convention);

// The targets as the CSV that ReadPlanTargets() and `eocal apply` (gimbal commands) read: id,
// ref_az_deg, ref_el_deg, ref_range_m (empty for a direction), 10 decimals.
std::string FormatPlanTargetsCsv(const std::vector<PlanTarget>& targets,
                                 AzimuthConvention convention);

// The plan as a self-contained HTML page: the predicted sigmas, the pointing-error map (one line
// per map elevation, against azimuth) and the candidates on the sky with the selected ones in
// red (`selected` may be empty).
std::string RenderPlanReport(const PlanResult& plan, const std::vector<PlanTarget>& candidates,
                             const std::vector<int>& selected, const PlanOptions& options,
                             const std::string& title = "eocal survey plan");

}  // namespace eocal

#endif  // EOCAL_PLAN_H_
