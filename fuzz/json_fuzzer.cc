// libFuzzer: the calibration JSON reader accepts or throws eocal::Error, nothing else.
#include <cstddef>
#include <cstdint>
#include <string>

#include "eocal/calibration_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const eocal::CalibrationRecord r = eocal::ParseCalibrationJson(text, "fuzz.json");
    (void)eocal::ParseCalibrationJson(eocal::FormatCalibrationJson(r), "round-trip");
  } catch (const eocal::Error&) {
  }
  return 0;
}
