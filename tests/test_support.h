// Helpers shared by the tests: data paths, synthetic surveys, running the eocal binary.
#ifndef EOCAL_TESTS_TEST_SUPPORT_H_
#define EOCAL_TESTS_TEST_SUPPORT_H_

#include <Eigen/Core>
#include <random>
#include <string>

#include "eocal/calibration.h"
#include "eocal/observations.h"

namespace eocal_test {

std::string DataPath(const std::string& name);
std::string TempDir();  // a fresh directory per call

Eigen::Matrix3d RandomRotation(std::mt19937* rng);

// A noise-free synthetic survey generated from `truth`: `n` targets at ranges in
// [min_range, max_range] spread over azimuth [0, 360) and elevation [min_el, max_el] deg.
struct SurveySpec {
  int n = 20;
  double min_range = 200.0, max_range = 3000.0;
  double min_el_deg = -5.0, max_el_deg = 60.0;
  bool gimbal_ranges = true;
  bool reference_ranges = true;
};
eocal::ObservationSet MakeSurvey(const eocal::Calibration& truth, const SurveySpec& spec,
                                 std::mt19937* rng);

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// Runs `eocal ARGS` and captures its output.
// Runs the eocal program with `args` (a shell command line; `env` is prepended as variable
// assignments). exit_code is -1 when the process ended by a signal.
CommandResult RunEocal(const std::string& args, const std::string& env = "");

bool FileExists(const std::string& path);
void WriteText(const std::string& path, const std::string& text);
std::string ReadText(const std::string& path);  // the whole file ("" when unreadable)
// How many times `what` occurs in `text` (overlapping ones too).
int CountOf(const std::string& text, const std::string& what);

}  // namespace eocal_test

#endif  // EOCAL_TESTS_TEST_SUPPORT_H_
