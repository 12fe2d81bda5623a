// Locating a target with an adjusted network (network.h): Gauss-Newton on its position with
// the trackers' calibrations held (each reading linearised as the adjustment does), then the
// covariance of the readings' noise and of the calibrations (dX/dtheta = -N^-1 J_X^T J_theta, C =
// N^-1 + G C_theta G^T).
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <set>

#include "eocal/angles.h"
#include "eocal/error.h"
#include "network/network_internal.h"
#include "network/network_schur.h"

namespace eocal {

int NetworkCalibration::TrackerIndex(const std::string& name) const {
  for (size_t k = 0; k < trackers.size(); ++k)
    if (trackers[k].name == name) return static_cast<int>(k);
  return -1;
}

NetworkCalibration NetworkCalibrationOf(const Network& network, const NetworkResult& result) {
  NetworkCalibration n;
  n.trackers = network.trackers;
  for (const NetworkTrackerResult& t : result.trackers) n.calibrations.push_back(t.calibration);
  n.tracker_covariance = result.tracker_covariance;
  n.length_unit = network.length_unit;
  return n;
}

namespace internal {

Eigen::Vector3d InitialPoint(const std::vector<NetworkTracker>& trackers,
                             const std::vector<Calibration>& calibrations,
                             const std::vector<NetworkReading>& readings) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero(), located = Eigen::Vector3d::Zero();
  int num_located = 0;
  for (const NetworkReading& r : readings) {
    const NetworkTracker& tracker = trackers[r.tracker];
    const Calibration& c = calibrations[r.tracker];
    // Into the site frame: X = nominal + M^T R (p + T).
    const Eigen::Matrix3d site_from_gimbal =
        tracker.local_from_site.transpose() * c.local_from_gimbal;
    const Eigen::Vector3d u =
        site_from_gimbal * GimbalDirectionOfReading(c, r.gimbal_az_deg, r.gimbal_el_deg);
    const Eigen::Vector3d origin =
        tracker.nominal_in_site + site_from_gimbal * c.translation_in_gimbal;
    if (std::isfinite(r.gimbal_range)) {
      located += origin + c.range_terms.Corrected(r.gimbal_range) * u;
      ++num_located;
    }
    const Eigen::Matrix3d perp = Eigen::Matrix3d::Identity() - u * u.transpose();
    a += perp;
    b += perp * origin;
  }
  if (num_located > 0) return located / num_located;
  return a.ldlt().solve(b);
}

}  // namespace internal

namespace {

// The whitened Jacobians of every reading at x: over x (rows x 3) and over the trackers'
// parameters (rows x their NumTrackerParameters(): the 7, then the terms), and the residuals.
struct Linearisation {
  Eigen::MatrixXd jx, jt;
  Eigen::VectorXd r;
};

Linearisation Linearise(const NetworkCalibration& n,
                        const std::vector<internal::TrackerFrame>& frames,
                        const std::vector<NetworkReading>& readings, const Eigen::Vector3d& x) {
  const int nt = static_cast<int>(n.trackers.size());
  int rows = 0;
  for (const NetworkReading& r : readings) rows += std::isfinite(r.gimbal_range) ? 3 : 2;
  std::vector<int> offset(nt + 1, 0);
  for (int k = 0; k < nt; ++k) offset[k + 1] = offset[k] + NumTrackerParameters(n.trackers[k]);
  Linearisation l{Eigen::MatrixXd::Zero(rows, 3), Eigen::MatrixXd::Zero(rows, offset[nt]),
                  Eigen::VectorXd::Zero(rows)};
  int row = 0;
  for (const NetworkReading& r : readings) {
    // The adjustment's own linearisation of a reading (network_schur.h).
    internal::ReadingRows rr;
    const int m = internal::LineariseReading(
        frames[r.tracker],
        internal::ReadingObservation(n.trackers[r.tracker], r.gimbal_az_deg, r.gimbal_el_deg,
                                     r.gimbal_range, 1.0),
        x, &rr, true);
    for (int i = 0; i < m; ++i) {
      l.r[row + i] = rr.r[i];
      for (int c = 0; c < 3; ++c) l.jx(row + i, c) = rr.jx[i][c];
      for (int c = 0; c < kNumParameters; ++c) l.jt(row + i, offset[r.tracker] + c) = rr.jt[i][c];
      int c = offset[r.tracker] + kNumParameters;
      for (int t : TrackerTermIds(n.trackers[r.tracker]))
        l.jt(row + i, c++) = rr.jt[i][frames[r.tracker].block.column[t]];
    }
    row += m;
  }
  return l;
}

}  // namespace

Intersection IntersectReadings(const NetworkCalibration& n,
                               const std::vector<NetworkReading>& readings) {
  std::set<int> trackers;
  bool range = false;
  for (size_t i = 0; i < readings.size(); ++i) {
    const NetworkReading& r = readings[i];
    if (r.tracker < 0 || r.tracker >= static_cast<int>(n.trackers.size()))
      throw Error("a reading of an unknown tracker", "name a tracker of the network");
    const internal::ReadingProblem problem =
        internal::CheckReadingValues(r.gimbal_az_deg, r.gimbal_el_deg, r.gimbal_range, 1.0, r.face);
    if (problem.column != nullptr)
      throw Error(
          "reading " + std::to_string(i + 1) + ": " + problem.what + " (" + problem.column + ")",
          problem.hint);
    trackers.insert(r.tracker);
    range = range || std::isfinite(r.gimbal_range);
  }
  if (readings.empty()) throw Error("no readings to intersect");
  if (trackers.size() == 1 && !range)
    throw Error("one tracker without a laser range sees a direction, not a point",
                "give the readings of a second tracker, or a laser range");
  Eigen::Vector3d x = internal::InitialPoint(n.trackers, n.calibrations, readings);
  std::vector<internal::TrackerFrame> frames;
  for (size_t k = 0; k < n.trackers.size(); ++k)
    frames.push_back(internal::FrameOf(n.trackers[k], internal::ThetaOf(n.calibrations[k])));
  Linearisation l;
  for (int iteration = 0; iteration < 20; ++iteration) {
    l = Linearise(n, frames, readings, x);
    const Eigen::Vector3d step = (l.jx.transpose() * l.jx).ldlt().solve(-l.jx.transpose() * l.r);
    x += step;
    if (step.norm() < 1e-10 * (1.0 + x.norm())) break;
  }
  l = Linearise(n, frames, readings, x);
  Intersection out;
  out.position_in_site = x;
  const Eigen::Matrix3d n_inv = (l.jx.transpose() * l.jx).inverse();
  out.covariance_from_readings = n_inv;
  out.covariance = n_inv;
  if (n.tracker_covariance.rows() == l.jt.cols()) {
    const Eigen::MatrixXd g = -n_inv * l.jx.transpose() * l.jt;
    out.covariance += g * n.tracker_covariance * g.transpose();
  }
  out.num_readings = static_cast<int>(readings.size());
  out.num_trackers = static_cast<int>(trackers.size());
  out.rms_whitened = std::sqrt(l.r.squaredNorm() / l.r.size());
  return out;
}

}  // namespace eocal
