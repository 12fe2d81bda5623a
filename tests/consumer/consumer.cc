// A minimal analysis tool linking the installed eocal package.
#include <cstdio>

#include "eocal/csv_reader.h"
#include "eocal/paper_flow.h"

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
  std::printf("pitch_offset_deg %.6f converged %d\n", calibration.pitch_offset_deg,
              summary.converged ? 1 : 0);
  return summary.converged ? 0 : 1;
}
