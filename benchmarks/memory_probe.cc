// Peak memory of one refinement: `eocal_memory_probe N batched|autodiff [ranges|angles]`.
// Prints the process's peak resident set before and after the refinement (getrusage), in MB.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "eocal/refine.h"
#include "eocal/simulate.h"

namespace {
double PeakRssMb() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s N batched|autodiff [ranges|angles] [residuals|no_residuals]\n",
                 argv[0]);
    return 2;
  }
  const int n = std::atoi(argv[1]);
  const bool autodiff = std::strcmp(argv[2], "autodiff") == 0;
  const bool ranges = argc < 4 || std::strcmp(argv[3], "angles") != 0;
  const bool residuals = argc < 5 || std::strcmp(argv[4], "no_residuals") != 0;
  eocal::SimulationOptions sim;
  sim.num_targets = n;
  sim.gimbal_ranges = ranges;
  const eocal::Calibration truth =
      eocal::Calibration::FromParameters({0.1, -0.2, 12.0}, Eigen::Vector3d(0.15, -0.1, 0.25),
                                         -0.05, eocal::AzimuthConvention::kNorthClockwise);
  const eocal::ObservationSet set = eocal::Simulate(sim, truth).observations;
  const double before = PeakRssMb();
  eocal::RefineOptions options;
  options.sigma_range = 0.3;
  options.num_threads = 2;
  options.compute_residuals = residuals;
  options.evaluation = autodiff ? eocal::RefineOptions::Evaluation::kAutoDiffPerObservation
                                : eocal::RefineOptions::Evaluation::kBatched;
  eocal::RefineResult result;
  eocal::RefineSummary summary;
  const auto start = std::chrono::steady_clock::now();
  eocal::Refine(options, set, &result, &summary);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double after = PeakRssMb();
  std::printf(
      "{\"n\": %d, \"evaluation\": \"%s\", \"ranges\": %s, \"seconds\": %.4f, \"iterations\": %d, "
      "\"peak_rss_before_mb\": %.1f, \"peak_rss_after_mb\": %.1f, \"refinement_peak_mb\": %.1f}\n",
      n, autodiff ? "autodiff" : "batched", ranges ? "true" : "false", seconds,
      summary.num_iterations, before, after, after - before);
  for (const auto& [name, sec] : summary.phase_seconds)
    std::fprintf(stderr, "  %s: %.4f s\n", name.c_str(), sec);
  return 0;
}
