// libFuzzer: any bytes given to the TPOINT readers (INDAT pointing files and term lists) either
// parse or throw eocal::Error; a parsed INDAT set is always valid, and a term list that parses
// gives a calibration or an eocal::Error.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "eocal/tpoint.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (bool south_zero : {false, true}) {
    eocal::TpointReadOptions options;
    options.south_zero_azimuth = south_zero;
    try {
      const eocal::TpointData d = eocal::ParseTpointIndat(text, "fuzz.dat", options);
      eocal::ValidateObservations(d.observations);
    } catch (const eocal::Error&) {
    }
  }
  (void)eocal::LooksLikeTpoint(text);
  try {
    const eocal::TpointTermList list = eocal::ParseTpointTermList(text, "fuzz.mod");
    (void)eocal::CalibrationFromTermList(list, "fuzz.mod");
    (void)eocal::FormatTpointTermList(list);
  } catch (const eocal::Error&) {
  }
  return 0;
}
