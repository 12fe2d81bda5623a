#include "eocal/types.h"

namespace eocal {
namespace {

constexpr LossType kLossTypes[] = {LossType::kNone,   LossType::kHuber,  LossType::kCauchy,
                                   LossType::kSoftL1, LossType::kArctan, LossType::kTukey};
constexpr Method kMethods[] = {Method::kSvd, Method::kPaper, Method::kCeres};

}  // namespace

const char* AzimuthConventionName(AzimuthConvention convention) {
  return convention == AzimuthConvention::kNorthClockwise ? "north_cw" : "x_ccw";
}

bool ParseAzimuthConvention(const std::string& name, AzimuthConvention* convention) {
  for (AzimuthConvention c :
       {AzimuthConvention::kNorthClockwise, AzimuthConvention::kXCounterClockwise}) {
    if (name == AzimuthConventionName(c)) {
      *convention = c;
      return true;
    }
  }
  return false;
}

const char* ObservationFormatName(ObservationFormat format) {
  switch (format) {
    case ObservationFormat::kAuto:
      return "auto";
    case ObservationFormat::kCsv:
      return "csv";
    case ObservationFormat::kTpoint:
      return "tpoint";
  }
  return "?";
}

bool ParseObservationFormat(const std::string& name, ObservationFormat* format) {
  for (ObservationFormat f :
       {ObservationFormat::kAuto, ObservationFormat::kCsv, ObservationFormat::kTpoint}) {
    if (name == ObservationFormatName(f)) {
      *format = f;
      return true;
    }
  }
  return false;
}

const char* LossTypeName(LossType loss) {
  switch (loss) {
    case LossType::kNone:
      return "none";
    case LossType::kHuber:
      return "huber";
    case LossType::kCauchy:
      return "cauchy";
    case LossType::kSoftL1:
      return "soft_l1";
    case LossType::kArctan:
      return "arctan";
    case LossType::kTukey:
      return "tukey";
  }
  return "?";
}

bool ParseLossType(const std::string& name, LossType* loss) {
  for (LossType l : kLossTypes) {
    if (name == LossTypeName(l)) {
      *loss = l;
      return true;
    }
  }
  return false;
}

std::string LossTypeNamesText() {
  std::string text;
  for (LossType l : kLossTypes) text += std::string(text.empty() ? "" : ", ") + LossTypeName(l);
  return text;
}

const char* MethodName(Method method) {
  switch (method) {
    case Method::kSvd:
      return "svd";
    case Method::kPaper:
      return "paper";
    case Method::kCeres:
      return "ceres";
  }
  return "?";
}

bool ParseMethod(const std::string& name, Method* method) {
  for (Method m : kMethods) {
    if (name == MethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

}  // namespace eocal
