// The option table (calibrate_options.h): each option's description, and how it is set from and
// written as text.
#include "eocal/calibrate_options.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>

#include "eocal/error.h"
#include "eocal/parameters.h"

namespace eocal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// How an option reads and writes its value in CalibrateOptions.
struct Access {
  // Sets the option from a value already checked against its kind and bounds.
  std::function<void(const std::string& value, const std::string& spelled, CalibrateOptions*)> set;
  std::function<std::string(const CalibrateOptions&)> get;
};

std::string NumberText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  // The shortest spelling that reads back to the same double.
  for (int digits = 1; digits < 17; ++digits) {
    char shorter[32];
    std::snprintf(shorter, sizeof(shorter), "%.*g", digits, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}
std::string BoolText(bool v) { return v ? "true" : "false"; }

// The OptionMethods bit of a method.
unsigned MethodBit(Method method) {
  return method == Method::kCeres ? kForCeres : method == Method::kSvd ? kForSvd : kForPaper;
}

std::string TermListText(const TermSet& terms) {
  std::string out;
  for (int k : terms) out += std::string(out.empty() ? "" : ",") + terms.Spelling(k);
  return out;
}

std::string FixedText(const FixedParameters& f) {
  std::string out;
  auto add = [&](const std::string& name) { out += (out.empty() ? "" : ",") + name; };
  if (f.rotation) add("rotation");
  if (f.translation[0] && f.translation[1] && f.translation[2]) {
    add("translation");
  } else {
    for (int k = 0; k < 3; ++k)
      if (f.translation[k]) add(std::string("t") + "xyz"[k]);
  }
  if (f.pitch_offset) add("pitch_offset");
  const std::string terms = TermListText(f.terms);
  if (!terms.empty()) add(terms);
  return out;
}

// Decimal text only (no hexadecimal, inf or nan, which strtod would take).
bool ParseNumber(const std::string& text, double* v) {
  const size_t n = text.size();
  size_t i = 0, digits = 0;
  if (i < n && (text[i] == '+' || text[i] == '-')) ++i;
  for (; i < n && std::isdigit(static_cast<unsigned char>(text[i])); ++i) ++digits;
  if (i < n && text[i] == '.')
    for (++i; i < n && std::isdigit(static_cast<unsigned char>(text[i])); ++i) ++digits;
  if (digits == 0) return false;
  if (i < n && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < n && (text[i] == '+' || text[i] == '-')) ++i;
    size_t exponent = 0;
    for (; i < n && std::isdigit(static_cast<unsigned char>(text[i])); ++i) ++exponent;
    if (exponent == 0) return false;
  }
  if (i != n) return false;
  *v = std::strtod(text.c_str(), nullptr);
  return std::isfinite(*v);
}

bool ParseBool(const std::string& text, bool* v) {
  if (text == "true" || text == "1") return *v = true, true;
  if (text == "false" || text == "0") return *v = false, true;
  return false;
}

std::string BoundsText(const CalibrateOption& o) {
  if (o.max == kInf) return std::string(o.min_open ? "> " : ">= ") + NumberText(o.min);
  return std::string(o.min_open ? "(" : "[") + NumberText(o.min) + ", " + NumberText(o.max) +
         (o.max_open ? ")" : "]");
}

// The number in `value`, checked against the option's kind and bounds.
double CheckedNumber(const CalibrateOption& o, const std::string& value,
                     const std::string& spelled) {
  double v = 0.0;
  if (!ParseNumber(value, &v) || (o.kind == OptionKind::kInteger && v != std::floor(v)))
    throw Error("invalid " + spelled + " '" + value + "': not a " +
                    (o.kind == OptionKind::kInteger ? "whole number" : "finite decimal number"),
                o.kind == OptionKind::kInteger ? "write a whole number, e.g. 10"
                                               : "write a decimal number, e.g. 5 or 0.5");
  const bool below = o.min_open ? !(v > o.min) : !(v >= o.min);
  const bool above = o.max_open ? !(v < o.max) : !(v <= o.max);
  if (below || above)
    throw Error(spelled + " must be " + (o.max == kInf ? BoundsText(o) : "in " + BoundsText(o)) +
                    (o.bounds_note.empty() ? "" : " (" + o.bounds_note + ")") + "; got " + value,
                o.help.substr(0, o.help.find('.') + 1));
  return v;
}

struct Entry {
  CalibrateOption option;
  Access access;
};

CalibrateOption Option(const char* name, OptionKind kind, const char* unit,
                       const char* default_value, unsigned methods, std::string help) {
  CalibrateOption o;
  o.name = name, o.kind = kind, o.unit = unit, o.default_value = default_value;
  o.methods = methods, o.help = std::move(help);
  return o;
}
CalibrateOption Bounded(CalibrateOption o, double min, bool min_open, double max, bool max_open) {
  o.min = min, o.min_open = min_open, o.max = max, o.max_open = max_open;
  return o;
}
CalibrateOption Choice(CalibrateOption o, std::string choices) {
  o.choices = std::move(choices);
  return o;
}

// Accessors of the plain fields.
Access NumberField(double RefineOptions::*field) {
  return {[field](const std::string& v, const std::string&, CalibrateOptions* o) {
            o->refine.*field = std::strtod(v.c_str(), nullptr);
          },
          [field](const CalibrateOptions& o) { return NumberText(o.refine.*field); }};
}
Access IntegerField(int RefineOptions::*field) {
  return {[field](const std::string& v, const std::string&, CalibrateOptions* o) {
            o->refine.*field = static_cast<int>(std::strtod(v.c_str(), nullptr));
          },
          [field](const CalibrateOptions& o) { return std::to_string(o.refine.*field); }};
}
Access BoolField(bool RefineOptions::*field) {
  return {[field](const std::string& v, const std::string&, CalibrateOptions* o) {
            bool b = false;
            ParseBool(v, &b);
            o->refine.*field = b;
          },
          [field](const CalibrateOptions& o) { return BoolText(o.refine.*field); }};
}

std::vector<Entry> MakeEstimationEntries();
std::vector<Entry> MakeSolverEntries();
std::vector<Entry> MakeAnalysisEntries();

const std::vector<Entry>& Entries() {
  static const std::vector<Entry> entries = [] {
    std::vector<Entry> all = MakeEstimationEntries();
    for (Entry& e : MakeSolverEntries()) all.push_back(std::move(e));
    for (Entry& e : MakeAnalysisEntries()) all.push_back(std::move(e));
    return all;
  }();
  return entries;
}

const Entry* FindEntry(const std::string& name) {
  for (const Entry& e : Entries())
    if (e.option.name == name) return &e;
  return nullptr;
}

}  // namespace

const char* OptionKindName(OptionKind kind) {
  switch (kind) {
    case OptionKind::kBool:
      return "bool";
    case OptionKind::kInteger:
      return "integer";
    case OptionKind::kNumber:
      return "number";
    case OptionKind::kChoice:
      return "choice";
    case OptionKind::kList:
      return "list";
    case OptionKind::kText:
      return "text";
  }
  return "?";
}

const std::vector<CalibrateOption>& CalibrateOptionTable() {
  static const std::vector<CalibrateOption> table = [] {
    std::vector<CalibrateOption> t;
    for (const Entry& e : Entries()) t.push_back(e.option);
    return t;
  }();
  return table;
}

const CalibrateOption* FindCalibrateOption(const std::string& name) {
  for (const CalibrateOption& o : CalibrateOptionTable())
    if (o.name == name) return &o;
  return nullptr;
}

std::string CalibrateOptionNamesText() {
  std::string out;
  for (const CalibrateOption& o : CalibrateOptionTable()) out += (out.empty() ? "" : ", ") + o.name;
  return out;
}

void SetCalibrateOption(const std::string& name, const std::string& value,
                        const std::string& spelled, CalibrateOptions* options) {
  const Entry* e = FindEntry(name);
  if (e == nullptr)
    throw Error("unknown option '" + name + "'", "the options are " + CalibrateOptionNamesText());
  const CalibrateOption& o = e->option;
  switch (o.kind) {
    case OptionKind::kBool: {
      bool b = false;
      if (!ParseBool(value, &b))
        throw Error("invalid " + spelled + " '" + value + "': not a bool", "write true or false");
      break;
    }
    case OptionKind::kInteger:
    case OptionKind::kNumber:
      CheckedNumber(o, value, spelled);
      break;
    default:
      break;
  }
  e->access.set(value, spelled, options);
}

std::string CalibrateOptionNumberText(double value) { return NumberText(value); }

std::string CalibrateOptionValue(const std::string& name, const CalibrateOptions& options) {
  const Entry* e = FindEntry(name);
  if (e == nullptr) throw Error("unknown option '" + name + "'");
  return e->access.get(options);
}

std::vector<std::pair<std::string, std::string>> CalibrateOptionValues(
    const CalibrateOptions& options) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Entry& e : Entries()) out.emplace_back(e.option.name, e.access.get(options));
  return out;
}

namespace {

// The estimator's options: the method, the refinement's model and loss, what it fits.
std::vector<Entry> MakeEstimationEntries() {
  std::vector<Entry> v;
  v.push_back(
      {Choice(Option("method", OptionKind::kChoice, "", "ceres", kForAnyMethod,
                     "Estimator: ceres (joint refinement of rotation, translation and pitch "
                     "offset, with uncertainty; docs/refinement.md), svd (closed form, eqs. 2-5, "
                     "d = 0), paper (the paper's flow, steps 1-9)."),
              "ceres, svd, paper"),
       {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
          if (!ParseMethod(v, &o->method))
            throw Error("invalid " + spelled + " '" + v + "'", "use ceres, svd or paper");
        },
        [](const CalibrateOptions& o) { return std::string(MethodName(o.method)); }}});
  v.push_back(
      {Choice(Option("loss", OptionKind::kChoice, "", "cauchy", kForCeres,
                     "Robust loss on the whitened residuals: none, huber, cauchy, "
                     "soft_l1, arctan, tukey."),
              LossTypeNamesText()),
       {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
          if (!ParseLossType(v, &o->refine.loss))
            throw Error("invalid " + spelled + " '" + v + "'", "use one of " + LossTypeNamesText());
        },
        [](const CalibrateOptions& o) { return std::string(LossTypeName(o.refine.loss)); }}});
  v.push_back({Bounded(Option("loss_scale_arcsec", OptionKind::kNumber, "arcsec", "0", kForCeres,
                              "Scale of the robust loss in arcsec (0 = 3 x --sigma_arcsec). The "
                              "range residual uses the same scale in units of --sigma_range_m."),
                       0.0, false, kInf, false),
               NumberField(&RefineOptions::loss_scale_arcsec)});
  v.push_back({Bounded(Option("sigma_arcsec", OptionKind::kNumber, "arcsec", "5", kForCeres,
                              "A priori standard deviation of a gimbal angle reading (arcsec). "
                              "Sets the angle/range weighting; the covariance is scaled by the a "
                              "posteriori variance factor."),
                       0.0, true, kInf, false),
               NumberField(&RefineOptions::sigma_arcsec)});
  v.push_back({Bounded(Option("sigma_range_m", OptionKind::kNumber, "length unit", "0.5", kForCeres,
                              "A priori standard deviation of a laser range (length unit of the "
                              "survey, metres for real surveys)."),
                       0.0, true, kInf, false),
               NumberField(&RefineOptions::sigma_range)});
  v.push_back({Option("use_ranges", OptionKind::kBool, "", "true", kForCeres,
                      "Use the laser ranges when present (false: angles only)."),
               BoolField(&RefineOptions::use_ranges)});
  v.push_back(
      {Option("terms", OptionKind::kList, "", "", kForCeres,
              "Terms to fit besides the 7 parameters, comma-separated, case-insensitive: " +
                  TermNamesText() +
                  " (CA collimation, NPAE axes non-perpendicularity, TF tube flexure cos "
                  "E, TX cot E, and TPOINT's first-order terms, e.g. HASA2 HECE3 NRX: "
                  "arcsec; RC laser range constant: length unit; RS laser range scale: ppm; "
                  "docs/terms.md). Axis and first-order terms need north_cw; IA/IE/AN/AW "
                  "are already the rotation and the pitch offset. auto[:CANDIDATES] "
                  "chooses the terms the data support (BIC and |t| >= 3, the path printed; "
                  "the default candidates: CA NPAE TF TX, the harmonics to "
                  "harmonic_frequency, ACEC ACES ECEC ECES, RC RS with ranges; "
                  "docs/statistics.md)."),
       {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
          std::string error;
          o->select_terms = false;
          o->refine.terms = TermSet{};
          o->term_selection.candidates = TermSet{};
          if (v == "auto" || v.rfind("auto:", 0) == 0) {
            o->select_terms = true;
            if (v.size() > 5 && !ParseTermList(v.substr(5), &o->term_selection.candidates, &error))
              throw Error("invalid " + spelled + "=auto candidates: " + error,
                          "terms: " + TermNamesText());
          } else if (v.rfind("auto", 0) == 0) {
            throw Error("invalid " + spelled + " '" + v + "'", "write auto or auto:CA,NPAE");
          } else if (!ParseTermList(v, &o->refine.terms, &error)) {
            throw Error("invalid " + spelled + ": " + error,
                        "terms: " + TermNamesText() + ", or auto[:CANDIDATES]");
          }
        },
        [](const CalibrateOptions& o) {
          if (!o.select_terms) return TermListText(o.refine.terms);
          const std::string c = TermListText(o.term_selection.candidates);
          return c.empty() ? std::string("auto") : "auto:" + c;
        }}});
  v.push_back(
      {Bounded(Option("harmonic_frequency", OptionKind::kInteger, "", "5", kForCeres,
                      "The highest frequency of the harmonics among the default candidates of "
                      "terms auto (results A, E, S; sine and cosine of A and E; 0: no "
                      "harmonics)."),
               0.0, false, 9.0, false),
       {[](const std::string& v, const std::string&, CalibrateOptions* o) {
          o->term_selection.max_harmonic_frequency =
              static_cast<int>(std::strtod(v.c_str(), nullptr));
        },
        [](const CalibrateOptions& o) {
          return std::to_string(o.term_selection.max_harmonic_frequency);
        }}});
  v.push_back({Option("fix", OptionKind::kList, "", "", kForCeres,
                      "Parameters held fixed at their initial values, comma-separated, "
                      "case-insensitive: " +
                          FixableNamesText() + " (a term only when it is fitted)."),
               {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
                  std::string error;
                  o->refine.fixed = FixedParameters{};
                  if (!o->refine.fixed.Parse(v, &error))
                    throw Error("invalid " + spelled + ": " + error,
                                "fixable: " + FixableNamesText());
                },
                [](const CalibrateOptions& o) { return FixedText(o.refine.fixed); }}});
  return v;
}

// The solver's options: the start, the outliers, the iterations, the evaluation, the threads.
std::vector<Entry> MakeSolverEntries() {
  std::vector<Entry> v;
  v.push_back({Option("initial", OptionKind::kText, "", "closed_form", kForCeres,
                      "Initial guess: closed_form (weighted closed form, iteratively reweighted "
                      "with a robust loss), paper (closed form then the paper's flow), or a "
                      "calibration JSON file whose values are the start (and the values of "
                      "--fix'ed parameters)."),
               {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
                  o->initial_path.clear();
                  o->refine.initial_calibration.reset();
                  if (v == "closed_form") {
                    o->refine.initial_guess = InitialGuess::kClosedForm;
                  } else if (v == "paper") {
                    o->refine.initial_guess = InitialGuess::kClosedFormThenPaper;
                  } else if (v.empty()) {
                    throw Error(spelled + " is empty",
                                "give closed_form, paper or a calibration JSON file");
                  } else {
                    o->refine.initial_guess = InitialGuess::kGiven;
                    o->initial_path = v;
                  }
                },
                [](const CalibrateOptions& o) {
                  switch (o.refine.initial_guess) {
                    case InitialGuess::kClosedForm:
                      return std::string("closed_form");
                    case InitialGuess::kClosedFormThenPaper:
                      return std::string("paper");
                    case InitialGuess::kGiven:
                      break;
                  }
                  return o.initial_path.empty() ? std::string("calibration") : o.initial_path;
                }}});
  v.push_back({Bounded(Option("outlier_threshold", OptionKind::kNumber, "", "0", kForCeres,
                              "An observation whose largest whitened residual exceeds this many "
                              "robust standard deviations (at least the a priori sigma) is an "
                              "outlier; 0: the w-test's family-wise critical value at "
                              "--w_test_alpha, so that a clean survey of any size flags none "
                              "but with that probability."),
                       0.0, false, kInf, false),
               NumberField(&RefineOptions::outlier_threshold)});
  v.push_back({Option("refit", OptionKind::kBool, "", "true", kForCeres,
                      "With a robust loss, solve again without the outliers (plain least "
                      "squares); the estimate and sigmas are then those of the inliers."),
               BoolField(&RefineOptions::refit_without_outliers)});
  v.push_back({Bounded(Option("max_iterations", OptionKind::kInteger, "", "100", kForCeres,
                              "Iteration limit of each solve."),
                       1.0, false, 1e6, false),
               IntegerField(&RefineOptions::max_iterations)});
  v.push_back(
      {Choice(Option("evaluation", OptionKind::kChoice, "", "batched", kForCeres,
                     "How the solver evaluates the cost: batched (analytic Jacobians accumulated "
                     "per block of observations) or autodiff (one automatically differentiated "
                     "residual block per observation: the straightforward formulation, the same "
                     "estimate to the solver's tolerance, about ten times slower and larger; the "
                     "reference and the baseline of docs/performance.md)."),
              "batched, autodiff"),
       {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
          if (v == "batched")
            o->refine.evaluation = RefineOptions::Evaluation::kBatched;
          else if (v == "autodiff")
            o->refine.evaluation = RefineOptions::Evaluation::kAutoDiffPerObservation;
          else
            throw Error("invalid " + spelled + " '" + v + "'",
                        "use batched (the default) or autodiff");
        },
        [](const CalibrateOptions& o) {
          return std::string(
              o.refine.evaluation == RefineOptions::Evaluation::kBatched ? "batched" : "autodiff");
        }}});
  CalibrateOption threads = Bounded(
      Option("threads", OptionKind::kInteger, "", "0", kForAnyMethod,
             "Threads for reading, the closed form, the solver, the tests and formatting the "
             "streamed residuals (0: every core of the machine)."),
      0.0, false, RefineOptions::kMaxThreads, false);
  threads.affects_result = false;
  threads.bounds_note = "0: every core";
  v.push_back({threads,
               {[](const std::string& v, const std::string&, CalibrateOptions* o) {
                  const int n = std::atoi(v.c_str());
                  o->refine.num_threads = n > 0 ? n : RefineOptions::EveryCore();
                },
                [](const CalibrateOptions& o) { return std::to_string(o.refine.num_threads); }}});
  return v;
}

// What runs around the estimate: the outputs' residuals, the tests, cross-validation, the paper's
// flow.
std::vector<Entry> MakeAnalysisEntries() {
  std::vector<Entry> v;
  v.push_back({Option("residuals", OptionKind::kBool, "", "true", kForAnyMethod,
                      "Write per-observation residuals into the JSON."),
               {[](const std::string& v, const std::string&, CalibrateOptions* o) {
                  ParseBool(v, &o->include_residuals);
                },
                [](const CalibrateOptions& o) { return BoolText(o.include_residuals); }}});
  v.push_back({Bounded(Option("cross_validate", OptionKind::kInteger, "", "0", kForCeres,
                              "K-fold cross-validation of the refinement (0: none; the number of "
                              "targets: leave-one-out; repeated ids are held out together): the "
                              "pointing error at directions not used in the fit, per axis, next "
                              "to the fit's own RMS."),
                       0.0, false, 1e9, false),
               {[](const std::string& v, const std::string& spelled, CalibrateOptions* o) {
                  o->cross_validate_folds = static_cast<int>(std::strtod(v.c_str(), nullptr));
                  if (o->cross_validate_folds == 1)
                    throw Error(spelled + "=1 holds every target out at once: nothing to fit",
                                "give 0 (none) or at least 2 folds (e.g. 10)");
                },
                [](const CalibrateOptions& o) { return std::to_string(o.cross_validate_folds); }}});
  v.push_back({Option("data_snooping", OptionKind::kBool, "", "false", kForCeres,
                      "Baarda's data snooping on the final least-squares fit: remove the "
                      "observation of largest |w| beyond the critical value of --w_test_alpha, "
                      "solve again, repeat; the removed ones are outliers (\"rejected\"). "
                      "docs/statistics.md."),
               BoolField(&RefineOptions::data_snooping)});
  v.push_back({Bounded(Option("w_test_alpha", OptionKind::kNumber, "", "0.001", kForCeres,
                              "Family-wise significance of the w-tests over all residual "
                              "components (the critical value grows with the survey so that a "
                              "blunder-free survey is flagged with this probability)."),
                       0.0, true, 1.0, true),
               NumberField(&RefineOptions::w_test_alpha)});
  v.push_back({Bounded(Option("test_power", OptionKind::kNumber, "", "0.8", kForCeres,
                              "Power of the w-test that sets the minimal detectable biases (MDB) "
                              "and the bias-to-noise ratios."),
                       0.0, true, 1.0, true),
               NumberField(&RefineOptions::test_power)});
  v.push_back(
      {Bounded(
           Option("paper_tolerance_deg", OptionKind::kNumber, "deg", "1e-07", kForPaper | kForCeres,
                  "The paper's flow stops when the azimuth and elevation RMS are both "
                  "below this (deg). The paper's options act with --method=paper, and "
                  "with ceres only through --initial=paper or the --report's "
                  "convergence plot (otherwise they are an error)."),
           0.0, true, kInf, false),
       {[](const std::string& v, const std::string&, CalibrateOptions* o) {
          o->refine.paper_flow.tolerance_deg = std::strtod(v.c_str(), nullptr);
        },
        [](const CalibrateOptions& o) { return NumberText(o.refine.paper_flow.tolerance_deg); }}});
  v.push_back({Bounded(Option("paper_max_iterations", OptionKind::kInteger, "", "10000",
                              kForPaper | kForCeres,
                              "The paper's flow: iteration cap (passes; it also stops when it "
                              "diverges)."),
                       1.0, false, 1e9, false),
               {[](const std::string& v, const std::string&, CalibrateOptions* o) {
                  o->refine.paper_flow.max_iterations =
                      static_cast<int>(std::strtod(v.c_str(), nullptr));
                },
                [](const CalibrateOptions& o) {
                  return std::to_string(o.refine.paper_flow.max_iterations);
                }}});
  v.push_back({Bounded(Option("initial_pitch_offset_deg", OptionKind::kNumber, "deg", "0",
                              kForPaper | kForCeres,
                              "The paper's flow: pitch offset before the first pass (deg)."),
                       -90.0, false, 90.0, false),
               {[](const std::string& v, const std::string&, CalibrateOptions* o) {
                  o->refine.paper_flow.initial_pitch_offset_deg = std::strtod(v.c_str(), nullptr);
                },
                [](const CalibrateOptions& o) {
                  return NumberText(o.refine.paper_flow.initial_pitch_offset_deg);
                }}});
  return v;
}

bool Given(const std::vector<std::string>& given, const std::string& name) {
  for (const std::string& g : given)
    if (g == name) return true;
  return false;
}

bool IsPaperFlowOption(const CalibrateOption& o) { return o.methods == (kForPaper | kForCeres); }

}  // namespace

std::optional<InertOption> FindInertOption(const CalibrateOptions& options,
                                           const std::vector<std::string>& given,
                                           bool paper_flow_runs) {
  const std::string method = MethodName(options.method);
  const unsigned bit = MethodBit(options.method);
  for (const CalibrateOption& o : CalibrateOptionTable()) {
    if (!Given(given, o.name)) continue;
    if (IsPaperFlowOption(o) && options.method != Method::kPaper &&
        (options.method == Method::kSvd ||
         !(paper_flow_runs || options.refine.initial_guess == InitialGuess::kClosedFormThenPaper)))
      return options.method == Method::kSvd
                 ? InertOption{o.name,
                               "method",
                               method,
                               "",
                               "",
                               "it is a flag of the paper's flow",
                               "drop it, or use method paper"}
                 : InertOption{o.name,
                               "method",
                               method,
                               "initial",
                               CalibrateOptionValue("initial", options),
                               "the refinement runs the paper's flow only with initial paper",
                               "drop it, or add initial paper (the refinement then starts from "
                               "the paper's flow)"};
    if ((o.methods & bit) == 0)
      return InertOption{o.name,
                         "method",
                         method,
                         "",
                         "",
                         "it is a flag of the ceres refinement",
                         "drop it, or use method ceres"};
    if (options.refine.loss == LossType::kNone &&
        (o.name == "loss_scale_arcsec" || o.name == "refit"))
      return InertOption{o.name,
                         "loss",
                         "none",
                         "",
                         "",
                         "it belongs to a robust loss",
                         "drop it, or choose a robust loss (" + LossTypeNamesText() + ")"};
    if (o.name == "harmonic_frequency" &&
        !(options.select_terms && options.term_selection.candidates.empty()))
      return InertOption{o.name,
                         "terms",
                         CalibrateOptionValue("terms", options),
                         "",
                         "",
                         "it sets the harmonics of the default candidates of terms auto",
                         "drop it, or give terms auto (without a candidate list)"};
    if (!options.refine.use_ranges && o.name == "sigma_range_m")
      return InertOption{
          o.name, "use_ranges", "false", "", "", "no range is used", "drop one of the two"};
  }
  return std::nullopt;
}

std::vector<std::pair<std::string, std::string>> RecordedCalibrateOptions(
    const CalibrateOptions& options) {
  const unsigned bit = MethodBit(options.method);
  std::vector<std::pair<std::string, std::string>> out;
  for (const CalibrateOption& o : CalibrateOptionTable()) {
    if (!o.affects_result || (o.methods & bit) == 0) continue;
    if (FindInertOption(options, {o.name})) continue;  // e.g. the paper's flow's, not run
    out.emplace_back(o.name, CalibrateOptionValue(o.name, options));
  }
  return out;
}

}  // namespace eocal
