// Flags shared by several subcommands and the helpers that turn them into library options.
#ifndef EOCAL_APPS_COMMON_FLAGS_H_
#define EOCAL_APPS_COMMON_FLAGS_H_

#include <gflags/gflags.h>

#include "eocal/calibrate.h"
#include "eocal/observations.h"
#include "eocal/output_files.h"
#include "eocal/read_observations.h"
#include "eocal/refine.h"

DECLARE_string(observations);
DECLARE_string(output);
DECLARE_string(method);
DECLARE_string(azimuth);
DECLARE_string(station);
DECLARE_double(refraction_k);
DECLARE_double(sigma_arcsec);
DECLARE_double(sigma_range_m);
DECLARE_string(loss);
DECLARE_string(fix);
DECLARE_bool(progress);
DECLARE_bool(tpoint_south_zero);
DECLARE_bool(residuals);
DECLARE_int32(threads);
DECLARE_int32(max_input_mb);
DECLARE_bool(use_ranges);
DECLARE_string(terms);
DECLARE_string(report);

#include "cli.h"

namespace eocal_cli {

// --azimuth as a convention (throws eocal::Error when invalid).
eocal::AzimuthConvention ConventionFromFlags();
// The reading flags (--format, --azimuth, --station, --refraction_k, --tpoint_south_zero,
// --max_input_mb, --threads) as library options.
eocal::ReadObservationsOptions ReadOptionsFromFlags();
// Reads --observations with --azimuth, --station and --refraction_k; prints warnings.
eocal::ObservationSet ReadObservationsFromFlags();
// Masks (weight 0) the observations named by --exclude; an unknown id is a usage error.
void ExcludeFromFlags(eocal::ObservationSet* set);
// Registers --observations (and --initial when it is a file) as inputs that no output may replace.
void AddInputFlags(eocal::OutputFiles* outputs);
// --threads, 0 meaning every core.
int ThreadsFromFlags();
// --max_input_mb in bytes.
size_t MaxInputBytesFromFlags();
eocal::RefineOptions RefineOptionsFromFlags();
// Flags that only the refinement reads, and those only the paper's flow reads: given with a method
// that does not use them they would be silently ignored, so they are a usage error (`where` is
// appended to the method in the message, e.g. " (manifest.csv:3)").
void CheckFlagsForMethod(eocal::Method method, const std::string& where = "");
// A refinement flag given with an option that takes its effect away (--loss_scale_arcsec or
// --refit with --loss=none, --sigma_range_m with --use_ranges=false) is a usage error; `ro` may
// be a batch survey's, whose manifest row set the option (`where` names it).
void CheckRefinementFlagsTakeEffect(const eocal::RefineOptions& ro, const std::string& where = "");
// Its range part, also for `eocal plan`: --sigma_range_m given with --use_ranges=false.
void CheckSigmaRangeTakesEffect(bool use_ranges, const std::string& where = "");
// The paper's flags with --method=ceres act only through a paper's flow that it runs: the
// initial guess of --initial=paper, or the convergence plot of calibrate's --report
// (`report_runs_paper_flow`); otherwise they are a usage error too.
void CheckPaperFlagsTakeEffect(const eocal::CalibrateOptions& options, bool report_runs_paper_flow,
                               const std::string& where = "");
// `check_method_flags`: a flag that --method does not use is a usage error (calibrate; compare
// runs every method).
eocal::CalibrateOptions CalibrateOptionsFromFlags(bool check_method_flags = true);

}  // namespace eocal_cli

#endif  // EOCAL_APPS_COMMON_FLAGS_H_
