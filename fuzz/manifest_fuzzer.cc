// libFuzzer: the batch manifest reader accepts or throws eocal::Error, nothing else.
#include <cstddef>
#include <cstdint>
#include <string>

#include "eocal/batch.h"
#include "eocal/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)eocal::ParseBatchManifest(text, "/nonexistent/fuzz/manifest.csv", eocal::BatchSurvey());
  } catch (const eocal::Error&) {
  }
  return 0;
}
