// Peak memory of one refinement: `eocal_memory_probe N batched|autodiff [ranges|angles]`; of
// one network adjustment: `eocal_memory_probe M network|network_ceres` (10 trackers each
// reading M targets, 10% known with 2 cm, laser ranges, the Cauchy loss).
// Prints the process's peak resident set before and after (getrusage), in MB.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "eocal/network.h"
#include "eocal/refine.h"
#include "eocal/simulate.h"

namespace {
double PeakRssMb() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}
// The network adjustment of a simulated site (see the header comment).
int ProbeNetwork(int targets, bool ceres) {
  eocal::SiteSimulationOptions sim;
  sim.num_trackers = 10;
  sim.num_targets = targets;
  sim.known_fraction = 0.1;
  sim.seed = 4321;
  const eocal::SimulatedSite site = eocal::SimulateSite(sim);
  const double before = PeakRssMb();
  eocal::NetworkOptions options;
  options.loss = eocal::LossType::kCauchy;
  options.num_threads = 2;
  if (ceres) options.solver = eocal::NetworkOptions::Solver::kCeres;
  const eocal::NetworkResult r = eocal::AdjustNetwork(site.network, options);
  const double after = PeakRssMb();
  std::printf(
      "{\"targets\": %d, \"observations\": %zu, \"solver\": \"%s\", \"seconds\": %.4f, "
      "\"initial_seconds\": %.4f, \"solve_seconds\": %.4f, \"covariance_seconds\": %.4f, "
      "\"iterations\": %d, \"peak_rss_before_mb\": %.1f, \"peak_rss_after_mb\": %.1f, "
      "\"adjustment_peak_mb\": %.1f}\n",
      targets, site.network.observations.size(), ceres ? "ceres" : "eocal", r.seconds,
      r.initial_seconds, r.solve_seconds, r.covariance_seconds, r.num_iterations, before, after,
      after - before);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s N batched|autodiff [ranges|angles] [residuals|no_residuals]\n",
                 argv[0]);
    return 2;
  }
  const int n = std::atoi(argv[1]);
  if (std::strncmp(argv[2], "network", 7) == 0)
    return ProbeNetwork(n, std::strcmp(argv[2], "network_ceres") == 0);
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
