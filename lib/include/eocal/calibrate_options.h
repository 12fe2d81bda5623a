// The options of one calibration (CalibrateOptions) and their one table: every option once, with
// its name -- the `eocal calibrate` flag, the Python keyword, the batch manifest column and the key
// of the calibration JSON's "options" object, all the same -- its kind, unit, default, bounds, the
// methods it acts for and the rule for when it takes no effect (FindInertOption). The command's
// flags, Python's keywords and the manifest's columns are made from this table and set through
// SetCalibrateOption(), so that the three front ends cannot differ (docs/formats.md, "Options").
//
//   CalibrateOptions options;
//   SetCalibrateOption("loss", "huber", "--loss", &options);       // throws eocal::Error
//   SetCalibrateOption("terms", "CA,NPAE", "--terms", &options);
//   if (auto inert = FindInertOption(options, {"loss", "terms"})) ...  // an error for the user
#ifndef EOCAL_CALIBRATE_OPTIONS_H_
#define EOCAL_CALIBRATE_OPTIONS_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "eocal/refine.h"
#include "eocal/term_selection.h"
#include "eocal/types.h"

namespace eocal {

struct CalibrateOptions {
  Method method = Method::kCeres;  // types.h
  RefineOptions refine;
  // Residuals per observation in the record (and the JSON).
  bool include_residuals = true;
  // K-fold cross-validation of the refinement (0: none); method ceres.
  int cross_validate_folds = 0;
  // Choose the terms (term_selection.h) instead of fitting refine.terms; method ceres.
  bool select_terms = false;
  TermSelectionOptions term_selection;
  // The calibration JSON named by option `initial` (refine.initial_guess kGiven): a front end
  // reads it into refine.initial_calibration (ReadInitialCalibration(), calibration_json.h).
  std::string initial_path;
};

enum class OptionKind { kBool, kInteger, kNumber, kChoice, kList, kText };
const char* OptionKindName(OptionKind kind);  // "bool", "integer", "number", "choice", ...

// The methods an option acts for (a mask of these bits).
enum OptionMethods : unsigned { kForCeres = 1u, kForSvd = 2u, kForPaper = 4u, kForAnyMethod = 7u };

struct CalibrateOption {
  std::string name;  // flag = keyword = manifest column = JSON key
  OptionKind kind;
  std::string unit;           // "arcsec", "deg", "length unit", "" (none)
  std::string default_value;  // as SetCalibrateOption() takes it
  // A number's bounds; `min_open` / `max_open`: the bound itself is outside.
  double min = 0.0, max = 0.0;
  bool min_open = false, max_open = false;
  std::string bounds_note;  // said with the bounds ("0: every core")
  std::string choices;      // kChoice: the values, comma-separated
  unsigned methods = kForAnyMethod;
  // True when the value changes the result (false: threads, which only change the speed).
  bool affects_result = true;
  std::string help;  // what it does, as --help shows it
};

// Every option, in a fixed order (the order of the JSON's "options").
const std::vector<CalibrateOption>& CalibrateOptionTable();
// The option named `name`, or null.
const CalibrateOption* FindCalibrateOption(const std::string& name);
// "method, loss, ..." (for "no such option" hints).
std::string CalibrateOptionNamesText();

// Sets option `name` of `options` from its text (the command's and the manifest's form; Python's
// values are turned into it): bools true/false (or 1/0), decimal numbers, comma lists. `spelled`
// names the option as the caller's user wrote it ("--loss", "loss") in the error. Throws
// eocal::Error (message and hint) for an unknown option or a value out of its kind or bounds.
void SetCalibrateOption(const std::string& name, const std::string& value,
                        const std::string& spelled, CalibrateOptions* options);

// The value of option `name` in `options`, as text SetCalibrateOption() takes back.
std::string CalibrateOptionValue(const std::string& name, const CalibrateOptions& options);
// A number as the table writes an option's value: the shortest text that reads back to it.
std::string CalibrateOptionNumberText(double value);
// Every option's value, in the table's order.
std::vector<std::pair<std::string, std::string>> CalibrateOptionValues(
    const CalibrateOptions& options);

// The options that act on a run of `options` and change its result, in the table's order: what
// Calibrate() records (CalibrationRecord::options) and what a batch compares to rerun a survey.
std::vector<std::pair<std::string, std::string>> RecordedCalibrateOptions(
    const CalibrateOptions& options);

// An option that was given but has no effect with the other options, and why.
struct InertOption {
  std::string name;           // the option given
  std::string because;        // the option that takes its effect away ("method", "loss", ...)
  std::string because_value;  // that option's value ("svd", "none", ...)
  std::string and_because, and_because_value;  // a second one, or empty
  std::string reason;                          // "it is a flag of the ceres refinement"
  std::string hint;                            // how to fix it, in the table's names
};
// The first option of `given` (names) that takes no effect with `options`: one of another method,
// the paper's flow's options with ceres unless it runs the paper's flow (initial=paper, or
// `paper_flow_runs` when the caller runs it for a report), a robust loss's options with loss
// none, the range sigma without ranges.
std::optional<InertOption> FindInertOption(const CalibrateOptions& options,
                                           const std::vector<std::string>& given,
                                           bool paper_flow_runs = false);

}  // namespace eocal

#endif  // EOCAL_CALIBRATE_OPTIONS_H_
