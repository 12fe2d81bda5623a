// A minimal analysis tool linking the installed eocal package through the umbrella header. It is
// built against an install tree that has no JSON headers on its include path.
#include <cstdio>

#include "eocal/eocal.h"

#ifdef NLOHMANN_JSON_VERSION_MAJOR
#error "the installed eocal headers must not include nlohmann/json.hpp"
#endif

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  eocal::CsvReadOptions read;
  read.convention = eocal::AzimuthConvention::kXCounterClockwise;
  const eocal::ObservationSet set = eocal::ReadObservationsCsv(argv[1], read);
  eocal::PaperFlowOptions options;
  options.tolerance_deg = 1e-10;
  eocal::Calibration calibration;
  eocal::PaperFlowSummary summary;
  eocal::EstimatePaperFlow(options, set, &calibration, &summary);
  // The typed record round-trips through the JSON text without the consumer seeing any JSON type.
  eocal::CalibrationRecord record;
  record.method = "paper";
  record.calibration = calibration;
  const eocal::CalibrationRecord back =
      eocal::ParseCalibrationJson(eocal::FormatCalibrationJson(record), "memory");
  std::printf("pitch_offset_deg %.6f converged %d version %s\n", back.calibration.pitch_offset_deg,
              summary.converged ? 1 : 0, back.eocal_version.c_str());
  return summary.converged ? 0 : 1;
}
