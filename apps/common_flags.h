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
DECLARE_bool(allow_unusable);
DECLARE_string(length_unit);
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
// The caption line of the TPOINT file ReadObservationsFromFlags() read ("" for a CSV).
const std::string& TpointCaptionOfObservations();
eocal::ObservationSet ReadObservationsFromFlags();
// Registers --observations (and --initial when it is a file) as inputs that no output may replace.
void AddInputFlags(eocal::OutputFiles* outputs);
// --threads, 0 meaning every core.
int ThreadsFromFlags();
// --max_input_mb in bytes.
size_t MaxInputBytesFromFlags();
// The calibration options given as flags (names of the option table, calibrate_options.h).
std::vector<std::string> GivenOptionFlags();
// The option table's text in the command's spelling: "use method ceres" -> "use --method=ceres".
std::string SpelledAsFlags(std::string text);
// A calibration option given as a flag that takes no effect with the others (another method's,
// the paper's flow's with ceres unless it runs -- --initial=paper, or calibrate's --report with
// `report_runs_paper_flow` --, a robust loss's with --loss=none, --sigma_range_m with
// --use_ranges=false) is a usage error; `where` names a batch survey whose manifest row set the
// other option (" (survey n1, manifest.csv:3)").
void CheckOptionFlagsTakeEffect(const eocal::CalibrateOptions& options, bool report_runs_paper_flow,
                                const std::string& where = "");
// --sigma_range_m given with --use_ranges=false, for `eocal plan`.
void CheckSigmaRangeTakesEffect(bool use_ranges, const std::string& where = "");
// Every calibration option from its flag (the option table); `check_method_flags`: a flag that
// takes no effect is a usage error (calibrate; compare runs every method). With --report the
// paper's flags may act through the report's convergence plot: calibrate checks them once more
// with CheckOptionFlagsTakeEffect(options, !FLAGS_report.empty()).
eocal::CalibrateOptions CalibrateOptionsFromFlags(bool check_method_flags = true);

}  // namespace eocal_cli

#endif  // EOCAL_APPS_COMMON_FLAGS_H_
