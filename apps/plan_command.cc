// `eocal plan`: survey design before going to the field.
#include <gflags/gflags.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli.h"
#include "common_flags.h"
#include "eocal/calibration_json.h"
#include "eocal/output_files.h"
#include "eocal/plan.h"

DEFINE_string(candidates, "",
              "plan: candidate targets CSV: id, ref_az_deg, ref_el_deg, ref_range_m (empty: a "
              "direction), or id, target_east_m, target_north_m, target_up_m.");
DEFINE_double(grid_az_step_deg, 0.0,
              "plan: generate candidates every this many degrees of azimuth (with --grid_el_deg; "
              "instead of --candidates).");
DEFINE_string(grid_el_deg, "",
              "plan: the elevations of the generated candidates, comma-separated.");
DEFINE_string(grid_range_m, "",
              "plan: the ranges of the generated candidates, comma-separated (length unit; none: "
              "directions, stars).");
DEFINE_int32(select, 0,
             "plan: choose the best K candidates (greedy optimal design by --criterion) and "
             "write them with --output (0: predict for every candidate).");
DEFINE_string(criterion, "worst_pointing",
              "plan: the design criterion of --select: worst_pointing (the largest predicted "
              "pointing error over the map) or d_optimal (the determinant of the covariance).");
DEFINE_int32(
    max_candidates, 100000,
    "plan: the most candidates a plan considers (a generated grid or a candidates file): "
    "each costs a 7x7 information matrix, the greedy selection a pass over all of them per "
    "selected target.");
DEFINE_double(map_range_m, 0.0,
              "plan: the pointing-error map at targets at this range (0: at directions, targets "
              "at infinity); default: the candidates' median range (directions when any is "
              "one).");
DECLARE_string(calibration);  // apply_command.cc

namespace eocal_cli {
namespace {

std::vector<double> NumberList(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  if (SplitList(text).size() !=
      static_cast<size_t>(std::count(text.begin(), text.end(), ',') + (text.empty() ? 0 : 1)))
    throw UsageError("--" + flag + ": an empty item in '" + text + "'",
                     "give numbers separated by single commas, e.g. 5,30,60");
  for (const std::string& item : SplitList(text)) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0' || !std::isfinite(v))
      throw UsageError("--" + flag + ": '" + item + "' is not a number",
                       "give comma-separated numbers");
    out.push_back(v);
  }
  return out;
}

std::vector<eocal::PlanTarget> CandidatesFromFlags(eocal::AzimuthConvention convention) {
  const bool grid =
      FlagGiven("grid_az_step_deg") || FlagGiven("grid_el_deg") || FlagGiven("grid_range_m");
  if (grid == !FLAGS_candidates.empty())
    throw UsageError(grid ? "--candidates and a generated grid given"
                          : "no candidates: give --candidates or --grid_az_step_deg",
                     "eocal plan --candidates=targets.csv, or --grid_az_step_deg=30 "
                     "--grid_el_deg=5,30,60 [--grid_range_m=500,2000]");
  if (!grid) return eocal::ReadPlanTargets(FLAGS_candidates, convention);
  if (!FlagGiven("grid_az_step_deg"))
    throw UsageError("a generated grid needs --grid_az_step_deg",
                     "e.g. --grid_az_step_deg=30 --grid_el_deg=5,30,60");
  if (!(FLAGS_grid_az_step_deg > 0 && FLAGS_grid_az_step_deg <= 360))
    throw UsageError("--grid_az_step_deg must be in (0, 360]");
  const std::vector<double> els = NumberList("grid_el_deg", FLAGS_grid_el_deg);
  if (els.empty()) throw UsageError("--grid_el_deg is required with --grid_az_step_deg");
  for (double el : els)
    if (std::abs(el) > 90) throw UsageError("--grid_el_deg: elevations are within [-90, 90]");
  const std::vector<double> ranges = NumberList("grid_range_m", FLAGS_grid_range_m);
  for (double r : ranges)
    if (!(r > 0)) throw UsageError("--grid_range_m: ranges must be > 0");
  // The size of the grid before it is made (a tiny step would ask for billions).
  const double count = std::ceil(360.0 / FLAGS_grid_az_step_deg) * static_cast<double>(els.size()) *
                       static_cast<double>(std::max<size_t>(1, ranges.size()));
  if (count > FLAGS_max_candidates)
    throw UsageError(
        "the grid asks for " + std::to_string(static_cast<long long>(count)) +
            " candidates, more than --max_candidates=" + std::to_string(FLAGS_max_candidates),
        "give a coarser --grid_az_step_deg or fewer elevations and ranges, or raise "
        "--max_candidates");
  return ranges.empty() ? eocal::SkyGridTargets(FLAGS_grid_az_step_deg, els, convention)
                        : eocal::RingTargets(FLAGS_grid_az_step_deg, els, ranges, convention);
}

eocal::PlanOptions PlanOptionsFromFlags() {
  eocal::PlanOptions o;
  o.sigmas.angle_arcsec = FLAGS_sigma_arcsec;
  CheckSigmaRangeTakesEffect(FLAGS_use_ranges);
  o.sigmas.range = FLAGS_sigma_range_m;
  o.sigmas.use_ranges = FLAGS_use_ranges;
  std::string error;
  if (!eocal::ParseTermList(FLAGS_terms, &o.terms, &error))
    throw UsageError("invalid --terms: " + error, "terms: " + eocal::TermNamesText());
  if (!eocal::ParseDesignCriterion(FLAGS_criterion, &o.criterion))
    throw UsageError("invalid --criterion '" + FLAGS_criterion + "'",
                     "use worst_pointing or d_optimal");
  o.nominal.convention = ConventionFromFlags();
  if (!FLAGS_calibration.empty()) {
    o.nominal = eocal::ReadCalibrationJson(FLAGS_calibration).calibration;
    if (FlagGiven("azimuth") && o.nominal.convention != ConventionFromFlags())
      throw UsageError("--calibration is in another azimuth convention than --azimuth",
                       "drop --azimuth: the calibration's convention is used");
  }
  o.map_range = FLAGS_map_range_m;
  eocal::CheckLengthUnit(FLAGS_length_unit);
  o.length_unit = FLAGS_length_unit;
  if (!o.IsValid(&error)) throw UsageError("invalid plan flags: " + error);
  return o;
}

void PrintPlan(const eocal::PlanResult& p, const char* what) {
  // Determined: estimable with a sigma within the practical bound (as eocal calibrate reports).
  int determined = 0;
  for (const eocal::PredictedSigma& s : p.sigmas) determined += s.sigma.value.has_value();
  std::fprintf(Messages(), "%s: %d targets, %d of %d parameters determined\n", what, p.num_targets,
               std::min(determined, p.num_parameters), p.num_parameters);
  for (const std::string& u : p.undetermined)
    std::fprintf(Messages(), "  undetermined: %s\n", u.c_str());
  for (const eocal::PredictedSigma& s : p.sigmas) {
    if (s.sigma.value)
      std::fprintf(Messages(), "  %-13s +- %10.4g %s\n", s.name.c_str(), *s.DisplaySigma(),
                   s.DisplayUnit(FLAGS_length_unit).c_str());
    else
      std::fprintf(Messages(), "  %-13s (%s)\n", s.name.c_str(), s.sigma.reason.c_str());
  }
  if (p.determined())
    std::fprintf(Messages(),
                 "  predicted pointing error (one sigma on the sky, from the calibration): worst "
                 "%.3f arcsec, RMS %.3f arcsec\n",
                 p.worst_pointing_arcsec, p.rms_pointing_arcsec);
}

// All the candidates against the selected targets, side by side: what the selection gives up.
void PrintComparison(const eocal::PlanResult& all, const eocal::PlanResult& selected) {
  std::fprintf(Messages(), "all %d candidates vs the %d selected (one sigma):\n", all.num_targets,
               selected.num_targets);
  std::fprintf(Messages(), "  %-22s %12s %12s %8s\n", "", "all", "selected", "ratio");
  auto row = [](const std::string& name, double a, double s) {
    std::fprintf(Messages(), "  %-22s %12.4g %12.4g %8.2f\n", name.c_str(), a, s, s / a);
  };
  for (size_t k = 0; k < all.sigmas.size() && k < selected.sigmas.size(); ++k) {
    const eocal::PredictedSigma& a = all.sigmas[k];
    const eocal::PredictedSigma& s = selected.sigmas[k];
    if (!a.sigma.value || !s.sigma.value) continue;
    row(a.name + " (" + a.DisplayUnit(FLAGS_length_unit) + ")", *a.DisplaySigma(),
        *s.DisplaySigma());
  }
  if (all.determined() && selected.determined()) {
    row("worst pointing (arcsec)", all.worst_pointing_arcsec, selected.worst_pointing_arcsec);
    row("RMS pointing (arcsec)", all.rms_pointing_arcsec, selected.rms_pointing_arcsec);
  }
}

}  // namespace

int RunPlan() {
  if (FLAGS_select < 0) throw UsageError("--select must be >= 0 (0: no selection)");
  if (!FLAGS_output.empty() && FLAGS_select == 0)
    throw UsageError("--output writes the selected targets: give --select=K");
  if (FlagGiven("criterion") && FLAGS_select == 0)
    throw UsageError("--criterion is the criterion of --select: give --select=K");
  eocal::OutputFiles outputs;
  outputs.AddInput("--candidates", FLAGS_candidates);
  outputs.AddInput("--calibration", FLAGS_calibration);
  outputs.AddOutput("--output", FLAGS_output);
  outputs.AddOutput("--report", FLAGS_report);
  outputs.Check();
  KeepMessagesOffStandardOutput(outputs);
  eocal::PlanOptions options = PlanOptionsFromFlags();
  if (FLAGS_max_candidates < 1) throw UsageError("--max_candidates must be >= 1");
  const std::vector<eocal::PlanTarget> candidates = CandidatesFromFlags(options.nominal.convention);
  if (candidates.size() > static_cast<size_t>(FLAGS_max_candidates))
    throw UsageError(
        FLAGS_candidates + " has " + std::to_string(candidates.size()) +
            " candidates, more than --max_candidates=" + std::to_string(FLAGS_max_candidates),
        "raise --max_candidates (each costs time in the selection), or thin the file");
  // The map where the targets are: at the candidates' median range unless given.
  if (!FlagGiven("map_range_m")) options.map_range = eocal::MedianRangeOf(candidates);
  if (options.map_range > 0)
    std::fprintf(Messages(),
                 "pointing-error map: at %g %s (the candidates' median range unless "
                 "--map_range_m)\n",
                 options.map_range, options.length_unit.c_str());
  else
    std::fprintf(Messages(),
                 "pointing-error map: at directions, targets at infinity (--map_range_m=R for a "
                 "range)\n");
  const eocal::PlanResult all = eocal::PredictSurvey(candidates, options);
  PrintPlan(all, "all candidates");
  std::vector<int> selected;
  eocal::PlanResult plan = all;
  if (FLAGS_select > 0) {
    // A long selection shows its progress (on a terminal: Progress's rule).
    Progress progress("selecting");
    eocal::PlanOptions selecting = options;
    selecting.progress = [&](int done, int total) {
      progress.Update(static_cast<double>(done) / total,
                      "(" + std::to_string(done) + "/" + std::to_string(total) + " targets)");
    };
    selected = eocal::SelectTargets(candidates, FLAGS_select, selecting);
    progress.Done();
    std::vector<eocal::PlanTarget> chosen;
    for (int i : selected) chosen.push_back(candidates[i]);
    plan = eocal::PredictSurvey(chosen, options);
    PrintPlan(plan, ("selected by " + FLAGS_criterion).c_str());
    PrintComparison(all, plan);
    if (!FLAGS_output.empty())
      outputs.Stage("--output", eocal::FormatPlanTargetsCsv(chosen, options.nominal.convention));
  }
  if (!FLAGS_report.empty())
    outputs.Stage("--report", eocal::RenderPlanReport(plan, candidates, selected, options));
  outputs.Commit();
  for (const char* flag : {"--output", "--report"})
    if (!outputs.PathOf(flag).empty())
      std::fprintf(Messages(), "wrote %s\n", outputs.PathOf(flag).c_str());
  return 0;
}

extern const Command kPlanCommand;
const Command kPlanCommand = {
    "plan",
    "design a survey: predicted sigmas, pointing-error map and the best K of candidate targets",
    "  eocal plan --candidates=targets.csv | --grid_az_step_deg=D --grid_el_deg=E1,E2 "
    "[--grid_range_m=R1,R2]\n"
    "             [--sigma_arcsec=5] [--sigma_range_m=0.5] [--use_ranges] [--terms=...]\n"
    "             [--select=K --criterion=worst_pointing|d_optimal --output=selected.csv]\n"
    "             [--report=plan.html]\n\n"
    "Predicts, from the Fisher information at --calibration (default: no installation error),\n"
    "the standard deviation of every parameter a survey of the targets would give, whether they\n"
    "determine them all, and the pointing error of the calibrated tracker over the sky. With\n"
    "--select=K it chooses the best K candidates and writes them as a target list that\n"
    "`eocal apply --calibration=... --input=selected.csv` turns into gimbal commands.\n\n"
    "Example (200 ground targets on rings, choose 12):\n"
    "  eocal plan --grid_az_step_deg=18 --grid_el_deg=0,5,15,30,45 --grid_range_m=300,1000,3000 "
    "\\\n             --sigma_range_m=0.3 --select=12 --output=selected.csv --report=plan.html",
    {"candidates",
     "grid_az_step_deg",
     "grid_el_deg",
     "grid_range_m",
     "max_candidates",
     "azimuth",
     {"calibration",
      "A calibration JSON at which to evaluate the design (default: no installation error, in "
      "the --azimuth convention)."},
     "sigma_arcsec",
     "sigma_range_m",
     "use_ranges",
     "terms",
     "select",
     "criterion",
     {"output",
      "The selected targets CSV (with --select): id, ref_az_deg, ref_el_deg, ref_range_m."},
     "map_range_m",
     "length_unit",
     {"report",
      "A self-contained HTML page: predicted sigmas, the pointing-error map, the targets."},
     {"v", "Verbosity of the diagnostics on stderr (0: warnings and errors)."}},
    &RunPlan};

}  // namespace eocal_cli
