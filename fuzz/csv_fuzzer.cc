// libFuzzer: any bytes given to the observations CSV reader either parse into a valid set or throw
// eocal::Error; nothing else (no crash, no other exception, no sanitizer report).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "eocal/csv_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (int variant = 0; variant < 2; ++variant) {
    eocal::CsvReadOptions options;
    options.max_line_bytes = 4096;
    if (variant == 1) options.station = eocal::GeodeticPosition{34.0, 108.0, 400.0};
    try {
      const eocal::ObservationSet set = eocal::ParseObservationsCsv(text, "fuzz.csv", options);
      eocal::ValidateObservations(set);  // a parsed set is always valid
    } catch (const eocal::Error&) {
    }
  }
  return 0;
}
