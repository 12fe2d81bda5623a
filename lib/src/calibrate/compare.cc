#include "eocal/compare.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "estimation/solver_state.h"

namespace eocal {

double LeastSquaresCost(const RefineOptions& options, const ObservationSet& set,
                        const Calibration& calibration) {
  const internal::SolverState state = internal::SolverState::FromCalibration(calibration);
  const internal::EvaluationPoint at(state);
  const double sigma_rad = options.sigma_arcsec / kArcsecPerRad;
  const double weight_scale = WeightNormalization(set);
  double cost = 0.0;
  for (int i = 0; i < set.size(); ++i) {
    const PointingObservation p = MakePointingObservation(
        set.observations[i], sigma_rad, options.sigma_range, options.use_ranges, weight_scale,
        set.reference_sigma_of(i), set.reference_sigma_vertical_of(i));
    double r[3];
    const int rows = internal::EvaluateAt(p, set.convention, at, r);
    for (int k = 0; k < rows; ++k) cost += 0.5 * r[k] * r[k];
  }
  return cost;
}

std::vector<MethodComparison> CompareMethods(const CalibrateOptions& options,
                                             const ObservationSet& set,
                                             const std::optional<Calibration>& truth) {
  std::vector<MethodComparison> rows;
  for (Method m : {Method::kSvd, Method::kPaper, Method::kCeres}) {
    CalibrateOptions o = options;
    o.method = m;
    MethodComparison row;
    Calibrate(o, set, &row.record, &row.summary);
    row.cost = LeastSquaresCost(options.refine, set, row.record.calibration);
    if (truth) {
      Eigen::Matrix<double, kNumParameters, 1> e =
          row.record.calibration.ParameterVector() - truth->ParameterVector();
      for (int k = 0; k < 3; ++k) e[k] = WrapDeg180(e[k]);
      row.error = e;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string FormatComparison(const std::vector<MethodComparison>& rows, bool with_truth) {
  std::string out;
  char buf[256];
  auto line = [&](const char* label, auto value_of) {
    std::snprintf(buf, sizeof(buf), "%-28s", label);
    out += buf;
    for (const MethodComparison& r : rows) {
      out += value_of(r);
    }
    out += "\n";
  };
  auto fmt = [&](const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof(b), f, v);
    return std::string(b);
  };
  auto right = [](const std::string& text) {
    return std::string(18 - std::min<size_t>(18, text.size()), ' ') + text;
  };
  // The methods ran on one set: one length unit.
  const std::string length_unit = rows.empty() ? "m" : rows.front().record.length_unit;
  line("", [&](const MethodComparison& r) { return right(r.record.method); });
  for (int k = 0; k < kNumParameters; ++k) {
    const ParameterInfo& info = InfoOfParameter(k);
    const std::string label = std::string(info.name) + " (" + UnitText(info, length_unit) + ")";
    line(label.c_str(), [&](const MethodComparison& r) {
      return fmt("%18.9f", r.record.calibration.ParameterVector()[k]);
    });
  }
  line("sigma pitch_offset (arcsec)", [&](const MethodComparison& r) {
    if (!r.record.has_sigma) return right("-");
    if (!r.record.sigma[kPitchOffset].value) return right("n/d");
    return fmt("%18.4g", *r.record.sigma[kPitchOffset].value * 3600.0);
  });
  line("rms az (arcsec)",
       [&](const MethodComparison& r) { return fmt("%18.4f", r.record.rms_az_deg * 3600); });
  line("rms el (arcsec)",
       [&](const MethodComparison& r) { return fmt("%18.4f", r.record.rms_el_deg * 3600); });
  line("sky rms (arcsec)",
       [&](const MethodComparison& r) { return fmt("%18.4f", r.record.sky_rms_arcsec); });
  line("cost (LS, all obs)", [&](const MethodComparison& r) { return fmt("%18.6g", r.cost); });
  line("time (ms)",
       [&](const MethodComparison& r) { return fmt("%18.3f", r.summary.seconds * 1e3); });
  line("usable", [&](const MethodComparison& r) { return right(r.summary.usable ? "yes" : "no"); });
  if (with_truth) {
    out += "error against the truth:\n";
    for (int k = 0; k < kNumParameters; ++k) {
      const bool angle = k <= kYaw || k == kPitchOffset;
      const double unit = angle ? 3600.0 : 1.0;
      const std::string label =
          std::string("  ") + ParameterName(k) + " (" + (angle ? "arcsec" : length_unit) + ")";
      line(label.c_str(), [&](const MethodComparison& r) {
        return r.error ? fmt("%18.5f", (*r.error)[k] * unit) : std::string(18, ' ');
      });
    }
  }
  return out;
}

}  // namespace eocal
