// The enums of the public API and their names: every enum <-> string conversion lives in
// types.cc (as Ceres' types.h / types.cc), so that flags, JSON and reports spell them alike.
#ifndef EOCAL_TYPES_H_
#define EOCAL_TYPES_H_

#include <string>

namespace eocal {

enum class AzimuthConvention {
  kNorthClockwise,     // "north_cw"
  kXCounterClockwise,  // "x_ccw", the paper's
};

// Robust loss on the whitened residuals (refine.h).
enum class LossType { kNone, kHuber, kCauchy, kSoftL1, kArctan, kTukey };

// The estimators of calibrate.h.
enum class Method {
  kSvd,    // "svd": the closed form (eqs. 2-5) with no pitch offset (d = 0)
  kPaper,  // "paper": the paper's flow (steps 1-9)
  kCeres,  // "ceres": the joint Ceres refinement (refine.h)
};

// "north_cw" or "x_ccw".
const char* AzimuthConventionName(AzimuthConvention convention);
// Parses "north_cw" / "x_ccw"; returns false (and leaves *convention) otherwise.
bool ParseAzimuthConvention(const std::string& name, AzimuthConvention* convention);

// Input formats of observations (read_observations.h).
enum class ObservationFormat {
  kAuto,    // "auto": tpoint when the file has TPOINT option records or no CSV header
  kCsv,     // "csv": the observations CSV (conventions.md)
  kTpoint,  // "tpoint": a TPOINT INDAT pointing file (stars, north_cw)
};

// "auto", "csv", "tpoint".
const char* ObservationFormatName(ObservationFormat format);
bool ParseObservationFormat(const std::string& name, ObservationFormat* format);

// "none", "huber", "cauchy", "soft_l1", "arctan", "tukey".
const char* LossTypeName(LossType loss);
bool ParseLossType(const std::string& name, LossType* loss);
// "none, huber, cauchy, soft_l1, arctan, tukey".
std::string LossTypeNamesText();

// "svd", "paper", "ceres".
const char* MethodName(Method method);
bool ParseMethod(const std::string& name, Method* method);

}  // namespace eocal

#endif  // EOCAL_TYPES_H_
