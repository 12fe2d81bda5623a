// One tracker's survey whose readings share targets (`eocal calibrate --targets`, docs/bundle.md,
// "One tracker, shared targets"): the readings name their targets, and a targets file gives each
// target's surveyed position and sigma once, so that repeated sightings of a target share one
// position and its survey error counts once. It is the network adjustment (network.h) of one
// tracker at the origin of the survey's local frame, with calibrate's options and record.
//
//   CalibrateOptions options;                 // calibrate's (SharedTargetsOptionNames() act)
//   if (auto inert = FindOptionInertWithTargets(options, given)) ...  // an error for the user
//   Network survey = ReadSurveyWithTargets(NetworkCsvFile("readings.csv"),
//                                          NetworkCsvFile("targets.csv"),
//                                          SurveyTracker(options, convention));
//   SharedTargetsCalibration c = CalibrateWithTargets(options, survey);
#ifndef EOCAL_SHARED_TARGETS_H_
#define EOCAL_SHARED_TARGETS_H_

#include <optional>
#include <string>
#include <vector>

#include "eocal/calibrate_options.h"
#include "eocal/calibration_record.h"
#include "eocal/network.h"

namespace eocal {

// The calibrate options (calibrate_options.h names) that act on a survey with a targets file:
// method (ceres only), loss, loss_scale_arcsec, sigma_arcsec, sigma_range_m, use_ranges, refit,
// max_iterations, threads, residuals, w_test_alpha, test_power and terms (the rigorous ones:
// CA NPAE TF TX RC RS).
const std::vector<std::string>& SharedTargetsOptionNames();

// The first option of `given` (names) that takes no effect with a targets file (one not in
// SharedTargetsOptionNames()), terms auto or a first-order term, or the method when it is not
// ceres (given or not); `because` is "targets".
std::optional<InertOption> FindOptionInertWithTargets(const CalibrateOptions& options,
                                                      const std::vector<std::string>& given);

// The survey's tracker: at the origin of its local frame (the site frame), with the options' a
// priori sigmas and terms, and `convention`.
NetworkTracker SurveyTracker(const CalibrateOptions& options, AzimuthConvention convention);

// The network options of calibrate's: the loss and its scale (loss_scale_arcsec in sigmas of the
// angles, 0: 3), the iterations, threads and the outlier verdict's refit, w_test_alpha and
// test_power (of the readings' MDB).
NetworkOptions NetworkOptionsOf(const CalibrateOptions& options);

struct SharedTargetsCalibration {
  // The tracker's record (TrackerRecord(), residuals with options.include_residuals) with the
  // options recorded, method "network".
  CalibrationRecord record;
  NetworkResult result;  // the adjusted targets, their verdict (mis-surveyed), each reading's
};

// Calibrates the one tracker of `survey` (ReadSurveyWithTargets(), network_csv.h). Without
// options.refine.use_ranges the ranges are dropped. Throws eocal::Error when the survey does not
// determine it (AdjustNetwork()).
SharedTargetsCalibration CalibrateWithTargets(const CalibrateOptions& options, Network survey);

}  // namespace eocal

#endif  // EOCAL_SHARED_TARGETS_H_
