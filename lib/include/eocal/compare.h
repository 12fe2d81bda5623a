// Runs several methods on the same observations and tabulates them side by side (what
// `eocal compare` prints), optionally against a known truth.
#ifndef EOCAL_COMPARE_H_
#define EOCAL_COMPARE_H_

#include <optional>
#include <string>
#include <vector>

#include "eocal/calibrate.h"

namespace eocal {

struct MethodComparison {
  CalibrationRecord record;
  CalibrateSummary summary;
  // 0.5 sum of squared whitened residuals (refine.h's model, no robust loss) over all
  // observations, with the sigmas of CalibrateOptions::refine.
  double cost = 0.0;
  // Estimate minus truth (ParameterIndex order, deg / length unit), when a truth is given.
  std::optional<Eigen::Matrix<double, kNumParameters, 1>> error;
};

// Runs svd, paper and ceres with `options` (its method is ignored).
std::vector<MethodComparison> CompareMethods(const CalibrateOptions& options,
                                             const ObservationSet& set,
                                             const std::optional<Calibration>& truth);

// The comparison as JSON text ("format": "eocal-comparison-1"): per method its parameters, sigmas
// (null with the reason when undetermined), RMS, cost, time, usability, summary and, with a truth,
// its error against it (docs/formats.md, "eocal compare").
std::string FormatComparisonJson(const std::vector<MethodComparison>& rows,
                                 const ObservationSet& set, bool with_truth);

// A plain-text table, one column per method.
std::string FormatComparison(const std::vector<MethodComparison>& rows, bool with_truth);

// 0.5 sum of squared whitened residuals of `calibration` (its axis and range terms included) on
// `set`, with the sigmas of `options` (no robust loss).
double LeastSquaresCost(const RefineOptions& options, const ObservationSet& set,
                        const Calibration& calibration);

}  // namespace eocal

#endif  // EOCAL_COMPARE_H_
