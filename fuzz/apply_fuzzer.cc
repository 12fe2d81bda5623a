// libFuzzer: the `eocal apply` input reader accepts or throws eocal::Error, nothing else.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "eocal/apply.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  eocal::CalibrationRecord record;
  record.calibration =
      eocal::Calibration::FromParameters({0.1, 0.2, 3.0}, Eigen::Vector3d(0.1, 0.2, 0.3), 0.01,
                                         eocal::AzimuthConvention::kNorthClockwise);
  eocal::ApplyOptions options;
  options.station = eocal::GeodeticPosition{34.0, 108.0, 400.0};
  try {
    (void)eocal::ApplyCalibrationToCsv(record, text, "fuzz.csv", options);
  } catch (const eocal::Error&) {
  }
  return 0;
}
