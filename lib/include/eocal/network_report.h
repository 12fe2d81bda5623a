// The site report of a network adjustment (`eocal adjust --report`, docs/bundle.md): one
// self-contained HTML file (inline SVG, no scripts, no network) with the verdict, each tracker's
// parameters and sigmas, a map of the site (the trackers, the targets with their error
// ellipses, the outliers and the mis-surveyed targets marked) and each tracker's residual plots.
#ifndef EOCAL_NETWORK_REPORT_H_
#define EOCAL_NETWORK_REPORT_H_

#include <string>

#include "eocal/network.h"

namespace eocal {

struct NetworkReportOptions {
  std::string title = "eocal network adjustment";
  std::string observations_path;  // shown in the header
  // The map draws at most this many targets (the known ones, the mis-surveyed and those with an
  // outlier reading first, then every k-th unknown one; the caption says how many), so that a
  // site of 100,000 targets gives a report of a few MB, not of 100,000 ellipses.
  int max_map_targets = 3000;
};

std::string RenderNetworkReport(const Network& network, const NetworkResult& result,
                                const NetworkReportOptions& options = NetworkReportOptions());

}  // namespace eocal

#endif  // EOCAL_NETWORK_REPORT_H_
