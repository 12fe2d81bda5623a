#include "test_support.h"

#include <sys/stat.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace eocal_test {

std::string DataPath(const std::string& name) {
  return std::string(EOCAL_TEST_DATA_DIR) + "/" + name;
}

std::string TempDir() {
  const char* base = std::getenv("TMPDIR");
  std::string tmpl = std::string(base ? base : "/tmp") + "/eocal_test_XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  const char* dir = mkdtemp(buf.data());
  return dir ? std::string(dir) : std::string("/tmp");
}

Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(*rng), g(*rng), g(*rng), g(*rng));
  q.normalize();
  return q.toRotationMatrix();
}

eocal::ObservationSet MakeSurvey(const eocal::Calibration& truth, const SurveySpec& spec,
                                 std::mt19937* rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  eocal::ObservationSet set;
  set.convention = truth.convention;
  set.source_name = "synthetic";
  for (int i = 0; i < spec.n; ++i) {
    const double az = 360.0 * (i + 0.5 * unit(*rng)) / spec.n;
    const double el = spec.min_el_deg + (spec.max_el_deg - spec.min_el_deg) * unit(*rng);
    const double range = spec.min_range + (spec.max_range - spec.min_range) * unit(*rng);
    const Eigen::Vector3d target = range * eocal::UnitVectorFromAzEl(az, el, truth.convention);
    // A reference without range is a direction to a target at infinity.
    const eocal::GimbalReading reading =
        spec.reference_ranges ? eocal::GimbalCommandForTarget(truth, target)
                              : eocal::GimbalCommandForDirection(truth, target.normalized());
    eocal::Observation o;
    o.gimbal_az_deg = reading.az_deg;
    o.gimbal_el_deg = reading.el_deg;
    if (spec.gimbal_ranges && spec.reference_ranges) o.gimbal_range = reading.range;
    if (spec.reference_ranges) {
      o.target_in_local = target;
    } else {
      o.target_in_local = target.normalized();
      o.reference_is_direction = true;
    }
    set.Add(o, "T" + std::to_string(i + 1));
  }
  return set;
}

CommandResult RunEocal(const std::string& args, const std::string& env) {
  CommandResult r;
  const std::string cmd =
      "(" + (env.empty() ? std::string() : env + " ") + "'" + EOCAL_BINARY + "' " + args + ") 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

int CountOf(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

bool FileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace eocal_test
