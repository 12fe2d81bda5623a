// Survey planning: Fisher information, predictions and greedy design (plan.h).
#include "eocal/plan.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "eocal/angles.h"
#include "eocal/csv_reader.h"
#include "eocal/error.h"
#include "eocal/refine.h"
#include "estimation/identifiability.h"
#include "estimation/refine_messages.h"
#include "estimation/solver_state.h"
#include "io/csv_lexer.h"
#include "io/csv_table.h"
#include "io/file_text.h"

namespace eocal {

const char* DesignCriterionName(DesignCriterion criterion) {
  return criterion == DesignCriterion::kWorstPointing ? "worst_pointing" : "d_optimal";
}

bool ParseDesignCriterion(const std::string& name, DesignCriterion* criterion) {
  for (DesignCriterion c : {DesignCriterion::kWorstPointing, DesignCriterion::kDOptimal}) {
    if (name == DesignCriterionName(c)) {
      *criterion = c;
      return true;
    }
  }
  return false;
}

bool PlanOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    *error = e;
    return false;
  };
  if (!(sigmas.angle_arcsec > 0) || !(sigmas.range > 0))
    return fail("the sigmas must be > 0 (--sigma_arcsec, --sigma_range_m)");
  if (!(map_az_step_deg > 0 && map_az_step_deg <= 360) || !(map_el_step_deg > 0))
    return fail("the map steps must be > 0 (and the azimuth step at most 360)");
  if (!(map_el_min_deg >= -90 && map_el_max_deg <= 90 && map_el_min_deg <= map_el_max_deg))
    return fail("the map elevations must be within [-90, 90], min <= max");
  if (!(map_range >= 0)) return fail("the map range must be >= 0 (0: directions)");
  if (AnyAxisTerm(terms) && nominal.convention != AzimuthConvention::kNorthClockwise)
    return fail("axis terms (CA, NPAE, TF, TX) are defined in the north_cw convention");
  if (AnyRangeTerm(terms) && !sigmas.use_ranges) return fail("the range terms need laser ranges");
  return true;
}

namespace {

// The estimated quantities: the 7 parameters, then the terms of the design.
struct Design {
  const PlanOptions& options;
  std::vector<int> terms;  // Term of each extra column
  int size() const { return kNumParameters + static_cast<int>(terms.size()); }

  explicit Design(const PlanOptions& o) : options(o) {
    for (int k : o.terms) terms.push_back(k);
  }

  // The solver state at the nominal calibration moved by `step` along coordinate `c`.
  internal::SolverState StateAt(int c, double step) const {
    Calibration cal = options.nominal;
    if (c >= 0 && c < kNumParameters) {
      Eigen::Matrix<double, kNumParameters, 1> v = cal.ParameterVector();
      v[c] += step;
      Calibration with = Calibration::FromParameters(
          {v[kRoll], v[kPitch], v[kYaw]}, v.segment<3>(kTx), v[kPitchOffset], cal.convention);
      with.terms = cal.terms;
      with.range_terms = cal.range_terms;
      with.first_order = cal.first_order;
      cal = with;
    } else if (c >= kNumParameters) {
      const int t = terms[c - kNumParameters];
      cal.SetTermValue(t, cal.TermValue(t) + step);
    }
    internal::SolverState s = internal::SolverState::FromCalibration(cal);
    s.with_terms = s.with_terms || !terms.empty();
    return s;
  }

  // Rows of the whitened residuals' Jacobian (central differences) for observing `target`
  // (with `sigma_rad` angles and the laser range of a position when used); returns the rows.
  int Jacobian(const PlanTarget& target, double sigma_rad, bool with_range,
               Eigen::Matrix<double, 3, Eigen::Dynamic>* j) const {
    Observation o;
    o.target_in_local = target.target_in_local;
    o.reference_is_direction = target.is_direction;
    const GimbalReading g = target.is_direction
                                ? GimbalCommandForDirection(options.nominal, target.target_in_local)
                                : GimbalCommandForTarget(options.nominal, target.target_in_local);
    o.gimbal_az_deg = g.az_deg;
    o.gimbal_el_deg = g.el_deg;
    if (!target.is_direction && with_range) o.gimbal_range = g.range;
    const PointingObservation p =
        MakePointingObservation(o, sigma_rad, options.sigmas.range, with_range, 1.0);
    const int n = size();
    j->setZero(3, n);
    int rows = 0;
    for (int c = 0; c < n; ++c) {
      // Steps of 1e-5 in each unit (deg, length, arcsec, m, ppm).
      const double h = 1e-5;
      const internal::SolverState sp = StateAt(c, h), sm = StateAt(c, -h);
      double rp[3], rm[3];
      rows = internal::EvaluateAt(p, options.nominal.convention, internal::EvaluationPoint(sp), rp);
      internal::EvaluateAt(p, options.nominal.convention, internal::EvaluationPoint(sm), rm);
      for (int r = 0; r < rows; ++r) (*j)(r, c) = (rp[r] - rm[r]) / (2 * h);
    }
    return rows;
  }

  // The Fisher information of observing `target` once.
  Eigen::MatrixXd Information(const PlanTarget& target) const {
    Eigen::Matrix<double, 3, Eigen::Dynamic> j;
    const int rows = Jacobian(target, options.sigmas.angle_arcsec / kArcsecPerRad,
                              options.sigmas.use_ranges, &j);
    return j.topRows(rows).transpose() * j.topRows(rows);
  }

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (int k = 0; k < kNumParameters; ++k) names.push_back(ParameterName(k));
    for (int t : terms) names.push_back(TermName(t));
    return names;
  }
};

// The map's directions (or targets at map_range) and the pointing Jacobians there: rows of the
// angle residuals per unit (radian) error, i.e. the on-sky pointing error per parameter.
struct PointingMap {
  std::vector<PlanTarget> points;
  std::vector<Eigen::Matrix<double, 2, Eigen::Dynamic>> rows;

  explicit PointingMap(const Design& d) : convention(d.options.nominal.convention) {
    const PlanOptions& o = d.options;
    std::vector<double> els;
    for (double el = o.map_el_min_deg; el <= o.map_el_max_deg + 1e-9; el += o.map_el_step_deg)
      els.push_back(el);
    points = o.map_range > 0
                 ? RingTargets(o.map_az_step_deg, els, {o.map_range}, o.nominal.convention)
                 : SkyGridTargets(o.map_az_step_deg, els, o.nominal.convention);
    for (const PlanTarget& p : points) {
      Eigen::Matrix<double, 3, Eigen::Dynamic> j;
      d.Jacobian(p, 1.0, false, &j);  // sigma 1 rad: rows are radians per unit
      rows.push_back(j.topRows(2));
    }
  }

  // Worst and RMS (arcsec) of the on-sky pointing error for parameter covariance `cov`.
  void Evaluate(const Eigen::MatrixXd& cov, double* worst, double* rms,
                std::vector<PointingPrediction>* out) const {
    *worst = 0.0;
    double sum = 0.0;
    for (size_t m = 0; m < points.size(); ++m) {
      const Eigen::Matrix2d v = rows[m] * cov * rows[m].transpose();
      const double sa = std::sqrt(std::max(0.0, v(0, 0))) * kArcsecPerRad;
      const double se = std::sqrt(std::max(0.0, v(1, 1))) * kArcsecPerRad;
      const double s = std::hypot(sa, se);
      *worst = std::max(*worst, s);
      sum += s * s;
      if (out) {
        const AzEl ae = AzElFromVector(points[m].target_in_local, convention);
        out->push_back({ae.az_deg, ae.el_deg, sa, se, s});
      }
    }
    *rms = points.empty() ? 0.0 : std::sqrt(sum / points.size());
  }
  AzimuthConvention convention;
};

Eigen::MatrixXd SumInformation(const Design& d, const std::vector<PlanTarget>& targets) {
  Eigen::MatrixXd f = Eigen::MatrixXd::Zero(d.size(), d.size());
  for (const PlanTarget& t : targets) f += d.Information(t);
  return f;
}

}  // namespace

PlanResult PredictSurvey(const std::vector<PlanTarget>& targets, const PlanOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid plan options: " + error);
  if (targets.empty()) throw Error("no targets to plan with", "give candidate targets");
  const Design d(options);
  Eigen::MatrixXd f = SumInformation(d, targets);
  // Directions only, and the map at directions: the translation has no effect on anything
  // asked; it is held (as the refinement holds it) instead of reported undetermined.
  const bool hold_translation =
      options.map_range == 0 && std::all_of(targets.begin(), targets.end(),
                                            [](const PlanTarget& t) { return t.is_direction; });
  std::vector<int> keep;
  for (int c = 0; c < d.size(); ++c)
    if (!(hold_translation && c >= kTx && c <= kTz)) keep.push_back(c);
  const std::vector<std::string> names = d.Names();
  std::vector<std::string> kept_names;
  Eigen::MatrixXd reduced(keep.size(), keep.size());
  for (size_t a = 0; a < keep.size(); ++a) {
    kept_names.push_back(names[keep[a]]);
    for (size_t b = 0; b < keep.size(); ++b) reduced(a, b) = f(keep[a], keep[b]);
  }
  const internal::IdentifiabilityAnalysis a =
      internal::AnalyzeIdentifiability(reduced, kept_names, 1e-8);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d.size(), d.size());
  for (size_t i = 0; i < keep.size(); ++i)
    for (size_t j = 0; j < keep.size(); ++j) cov(keep[i], keep[j]) = a.pseudo_inverse(i, j);
  PlanResult r;
  r.num_targets = static_cast<int>(targets.size());
  r.num_parameters = static_cast<int>(keep.size());
  r.rank = a.rank;
  r.undetermined = a.undetermined;
  for (int c = 0; c < d.size(); ++c) {
    PredictedSigma p;
    p.name = names[c];
    p.unit =
        c < kNumParameters ? InfoOfParameter(c).unit : InfoOfTerm(d.terms[c - kNumParameters]).unit;
    const auto at = std::find(keep.begin(), keep.end(), c);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(keep.size());
    if (at != keep.end()) e[at - keep.begin()] = 1.0;
    if (at == keep.end()) {
      p.sigma.reason = "held: no effect on directions";
    } else if (a.IsEstimable(e)) {
      // The practical bound of eocal calibrate (refine.h): beyond it, not determined either.
      const double sigma = std::sqrt(std::max(0.0, cov(c, c)));
      const bool translation = c >= kTx && c <= kTz;
      const double bound =
          translation ? RefineOptions().max_translation_sigma_in_range_sigmas * options.sigmas.range
          : c < kNumParameters ? RefineOptions().max_angle_sigma_deg
                               : std::numeric_limits<double>::infinity();
      if (sigma > bound)
        p.sigma.reason = internal::SigmaBeyondBoundReason(sigma, translation, bound);
      else
        p.sigma.value = sigma;
    } else {
      p.sigma.reason = "not determined by these targets";
    }
    r.sigmas.push_back(p);
  }
  PointingMap map(d);
  if (r.determined())
    map.Evaluate(cov, &r.worst_pointing_arcsec, &r.rms_pointing_arcsec, &r.map);
  else
    r.worst_pointing_arcsec = r.rms_pointing_arcsec = std::numeric_limits<double>::infinity();
  return r;
}

std::vector<int> SelectTargets(const std::vector<PlanTarget>& candidates, int k,
                               const PlanOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("invalid plan options: " + error);
  if (k < 1 || k > static_cast<int>(candidates.size()))
    throw Error("cannot select " + std::to_string(k) + " of " + std::to_string(candidates.size()) +
                    " candidates",
                "give --select=K with 1 <= K <= the number of candidates");
  const Design d(options);
  const int n = d.size();
  std::vector<Eigen::MatrixXd> info;
  Eigen::MatrixXd all = Eigen::MatrixXd::Zero(n, n);
  for (const PlanTarget& c : candidates) {
    info.push_back(d.Information(c));
    all += info.back();
  }
  // The ridge: a tiny prior on each coordinate, relative to what all candidates together give.
  Eigen::MatrixXd ridge = Eigen::MatrixXd::Zero(n, n);
  for (int c = 0; c < n; ++c) ridge(c, c) = 1e-9 * std::max(all(c, c), 1e-300);
  PointingMap map(d);
  std::vector<int> chosen;
  std::vector<bool> used(candidates.size(), false);
  Eigen::MatrixXd f = ridge;
  for (int step = 0; step < k; ++step) {
    int best = -1;
    double best_value = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < candidates.size(); ++i) {
      if (used[i]) continue;
      const Eigen::MatrixXd trial = f + info[i];
      double value = 0.0;
      if (options.criterion == DesignCriterion::kDOptimal) {
        value = -2.0 * Eigen::LLT<Eigen::MatrixXd>(trial)
                           .matrixL()
                           .toDenseMatrix()
                           .diagonal()
                           .array()
                           .log()
                           .sum();  // log det of the covariance
      } else {
        double rms = 0.0;
        map.Evaluate(trial.inverse(), &value, &rms, nullptr);
      }
      if (value < best_value) best_value = value, best = static_cast<int>(i);
    }
    used[best] = true;
    chosen.push_back(best);
    f += info[best];
    if (options.progress) options.progress(step + 1, k);
  }
  return chosen;
}

std::vector<PlanTarget> SkyGridTargets(double az_step_deg, const std::vector<double>& el_deg,
                                       AzimuthConvention convention) {
  std::vector<PlanTarget> out;
  for (double el : el_deg) {
    for (double az = 0.0; az < 360.0 - 1e-9; az += az_step_deg) {
      PlanTarget t;
      char id[64];
      std::snprintf(id, sizeof(id), "A%.6gE%.6g", az, el);
      t.id = id;
      t.target_in_local = UnitVectorFromAzEl(az, el, convention);
      t.is_direction = true;
      out.push_back(t);
      if (std::abs(el) >= 90.0) break;  // one at the pole
    }
  }
  return out;
}

std::string PredictedSigma::DisplayUnit(const std::string& length_unit) const {
  return unit == "deg" ? "arcsec" : unit == "length" ? length_unit : unit;
}

std::optional<double> PredictedSigma::DisplaySigma() const {
  if (!sigma.value) return std::nullopt;
  return *sigma.value * (unit == "deg" ? 3600.0 : 1.0);
}

double MedianRangeOf(const std::vector<PlanTarget>& candidates) {
  std::vector<double> ranges;
  for (const PlanTarget& t : candidates) {
    if (t.is_direction) return 0.0;
    ranges.push_back(t.target_in_local.norm());
  }
  if (ranges.empty()) return 0.0;
  std::nth_element(ranges.begin(), ranges.begin() + ranges.size() / 2, ranges.end());
  return ranges[ranges.size() / 2];
}

std::vector<PlanTarget> RingTargets(double az_step_deg, const std::vector<double>& el_deg,
                                    const std::vector<double>& ranges,
                                    AzimuthConvention convention) {
  std::vector<PlanTarget> out;
  for (double range : ranges) {
    for (PlanTarget t : SkyGridTargets(az_step_deg, el_deg, convention)) {
      char id[96];
      std::snprintf(id, sizeof(id), "%sR%.6g", t.id.c_str(), range);
      t.id = id;
      t.target_in_local *= range;
      t.is_direction = false;
      out.push_back(t);
    }
  }
  return out;
}

std::vector<PlanTarget> ReadPlanTargets(const std::string& path, AzimuthConvention convention) {
  const std::string text = ReadFileToString(path);
  internal::CsvLexer lexer(path);
  internal::ContentLines lines(internal::StripBom(text), lexer, 1 << 16, "#", "a target line");
  std::vector<internal::Field> fields;
  const internal::CsvHeader header = internal::ReadCsvHeader(
      &lines, &lexer, &fields, "the targets need a header line and one target per line");
  const bool local = header.Has("target_east_m");
  const char* hint =
      "give ref_az_deg, ref_el_deg (and ref_range_m; empty: a direction), or "
      "target_east_m, target_north_m, target_up_m";
  if (local) {
    header.Require({"target_east_m", "target_north_m", "target_up_m"}, lexer, hint);
  } else {
    header.Require({"ref_az_deg", "ref_el_deg"}, lexer, hint);
  }
  std::vector<PlanTarget> out;
  std::string_view line;
  int line_no = 0;
  while (lines.Next(&line, &line_no)) {
    lexer.Split(line, line_no, &fields);
    header.CheckFieldCount(fields, line, line_no, lexer, "one value per header column");
    auto number = [&](const char* name) {
      return lexer.Number(fields[header.Find(name)], line_no, name);
    };
    PlanTarget t;
    if (header.Has("id")) t.id = std::string(internal::Trim(fields[header.Find("id")].text));
    if (t.id.empty()) t.id = "T" + std::to_string(out.size() + 1);
    if (local) {
      t.target_in_local =
          Eigen::Vector3d(number("target_east_m"), number("target_north_m"), number("target_up_m"));
      if (!(t.target_in_local.norm() > 1e-3))
        lexer.Fail(line_no, 1, "the target is at the station", "targets must be away from it");
    } else {
      const double az = number("ref_az_deg"), el = number("ref_el_deg");
      if (std::abs(az) > 360 || std::abs(el) > 90)
        lexer.Fail(line_no, fields[header.Find("ref_el_deg")].column,
                   "azimuth or elevation out of range", "degrees: |az| <= 360, |el| <= 90");
      t.target_in_local = UnitVectorFromAzEl(az, el, convention);
      const int k = header.Find("ref_range_m");
      t.is_direction = k < 0 || internal::Trim(fields[k].text).empty();
      if (!t.is_direction) {
        const double r = number("ref_range_m");
        if (!(r > 0)) lexer.Fail(line_no, fields[k].column, "the range must be > 0", hint);
        t.target_in_local *= r;
      }
    }
    out.push_back(t);
  }
  if (out.empty()) lexer.Fail(header.line, 1, "no targets after the header");
  return out;
}

std::string FormatPlanTargetsCsv(const std::vector<PlanTarget>& targets,
                                 AzimuthConvention convention) {
  std::string out = "id,ref_az_deg,ref_el_deg,ref_range_m\n";
  char buf[160];
  for (const PlanTarget& t : targets) {
    const AzEl ae = AzElFromVector(t.target_in_local, convention);
    if (t.is_direction) {
      std::snprintf(buf, sizeof(buf), ",%.10f,%.10f,\n", ae.az_deg, ae.el_deg);
    } else {
      std::snprintf(buf, sizeof(buf), ",%.10f,%.10f,%.6f\n", ae.az_deg, ae.el_deg,
                    t.target_in_local.norm());
    }
    out += internal::QuoteField(t.id) + buf;
  }
  return out;
}

}  // namespace eocal
