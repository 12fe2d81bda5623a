// What determines a network (network.h): every block is named when it is not.
#include <set>
#include <string>

#include "eocal/error.h"
#include "eocal/observations.h"
#include "network/network_internal.h"

namespace eocal {
namespace internal {
namespace {

void CheckObservation(const Network& network, const NetworkObservation& o) {
  const SourceLocation where{network.source_name, o.source_line, 0};
  if (o.tracker < 0 || o.tracker >= static_cast<int>(network.trackers.size()) || o.target < 0 ||
      o.target >= static_cast<int>(network.targets.size()))
    throw Error(where, "an observation of an unknown tracker or target",
                "every observation names a tracker of the trackers file and a target of the "
                "targets file");
  const ReadingProblem problem =
      CheckReadingValues(o.gimbal_az_deg, o.gimbal_el_deg, o.gimbal_range, o.weight, o.face);
  if (problem.column != nullptr) throw Error(where, problem.what, problem.hint);
}

}  // namespace

ReadingProblem CheckReadingValues(double gimbal_az_deg, double gimbal_el_deg, double gimbal_range,
                                  double weight, int face) {
  const char* range_hint =
      face == 2 ? "azimuths in [-360, 360], elevations in [90, 270] degrees (face 2)"
                : "azimuths in [-360, 360], elevations in [-90, 90] degrees (face 1)";
  if (face != 1 && face != 2) return {"face", "face is 1 or 2", "leave it empty for face 1"};
  if (!(std::abs(gimbal_az_deg) <= limits::kMaxAbsAzimuthDeg))
    return {"gimbal_az_deg", "a gimbal reading out of range", range_hint};
  const double lo = face == 2 ? limits::kMinFace2ElevationDeg : limits::kMinElevationDeg;
  const double hi = face == 2 ? limits::kMaxFace2ElevationDeg : limits::kMaxElevationDeg;
  if (!(gimbal_el_deg >= lo && gimbal_el_deg <= hi))
    return {"gimbal_el_deg", "a gimbal reading out of range", range_hint};
  if (!std::isnan(gimbal_range) && !(gimbal_range > 0.0 && gimbal_range <= limits::kMaxRange))
    return {"gimbal_range_m", "a laser range must be > 0",
            "leave the cell empty when not measured"};
  if (!(weight >= 0.0 && std::isfinite(weight)))
    return {"weight", "a weight must be >= 0", "0 masks the observation"};
  return {};
}

namespace {

// What tracker k's terms lack before any solve: terms it cannot have, ranges for RC and RS.
std::string TermCauses(const Network& network, const NetworkLayout& layout, int k) {
  const NetworkTracker& tracker = network.trackers[k];
  if (tracker.terms.empty()) return "";
  const std::string head = "\n  tracker '" + tracker.name + "': ";
  const std::string problem = NetworkTermsProblem(tracker.terms, tracker.convention);
  if (!problem.empty()) return head + problem;
  std::set<double> ranges;
  for (int i : layout.of_tracker[k])
    if (std::isfinite(network.observations[i].gimbal_range))
      ranges.insert(network.observations[i].gimbal_range);
  if (tracker.terms.Contains(kTermRC) && ranges.empty())
    return head + "RC needs laser ranges, and it has none";
  if (tracker.terms.Contains(kTermRS) && ranges.size() < 2)
    return head + "RS needs laser ranges of two or more distances";
  return "";
}

}  // namespace

NetworkLayout CheckNetworkDetermined(const Network& network) {
  NetworkLayout layout;
  layout.of_target.resize(network.targets.size());
  layout.of_tracker.resize(network.trackers.size());
  for (size_t i = 0; i < network.observations.size(); ++i) {
    const NetworkObservation& o = network.observations[i];
    CheckObservation(network, o);
    if (o.weight == 0.0) continue;  // masked
    layout.of_target[o.target].push_back(static_cast<int>(i));
    layout.of_tracker[o.tracker].push_back(static_cast<int>(i));
  }
  std::string causes;
  for (size_t j = 0; j < network.targets.size(); ++j) {
    const NetworkTarget& t = network.targets[j];
    if (t.known) continue;
    std::set<int> trackers;
    bool range = false;
    for (int i : layout.of_target[j]) {
      trackers.insert(network.observations[i].tracker);
      range = range || std::isfinite(network.observations[i].gimbal_range);
    }
    if (trackers.empty())
      causes += "\n  target '" + t.id + "': unknown and seen by no tracker";
    else if (trackers.size() == 1 && !range)
      causes += "\n  target '" + t.id +
                "': unknown and seen by one tracker without a range (its distance is free)";
  }
  for (size_t k = 0; k < network.trackers.size(); ++k) {
    int known = 0;
    for (int i : layout.of_tracker[k])
      known += network.targets[network.observations[i].target].known;
    if (known < 3)
      causes += "\n  tracker '" + network.trackers[k].name + "': " + std::to_string(known) +
                " observation(s) of known targets; at least 3 are needed (its initial guess "
                "and datum)";
    causes += TermCauses(network, layout, static_cast<int>(k));
  }
  if (!causes.empty())
    throw Error(SourceLocation{network.source_name, 0, 0},
                "the network is not determined:" + causes,
                "add observations of the blocks named (a second tracker or a laser range for "
                "an unknown target, known targets for a tracker, laser ranges for its RC and "
                "RS), or drop them (or the terms)");
  return layout;
}

}  // namespace internal
}  // namespace eocal
