// Internal: the network's own solver (network_schur.cc): each reading linearised analytically,
// the normal equations reduced to the trackers' parameters target by target (the Schur
// complement), the Levenberg-Marquardt loop; the covariance uses the same reduction.
#ifndef EOCAL_SRC_NETWORK_NETWORK_SCHUR_H_
#define EOCAL_SRC_NETWORK_NETWORK_SCHUR_H_

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <type_traits>
#include <vector>

#include "model/axis_frame.h"
#include "network/network_internal.h"

namespace eocal {
namespace internal {

// A tracker's parameters as the readings' linearisation uses them: R^T (R = local_from_gimbal)
// and its derivatives over roll, pitch and yaw (per degree), M = local_from_site, T, cos and sin
// of d; with terms (the tracker lists some), their values in solver units (rad, length, a
// fraction), their axis frame (axis_frame.h) and which of the 6 the tracker fits.
struct TrackerFrame {
  Eigen::Matrix3d rt, drt[3];
  Eigen::Matrix3d local_from_site, rt_m;  // M and R^T M
  double t[3];
  double cos_d, sin_d, d_rad;
  Eigen::Vector3d nominal;
  AzimuthConvention convention;
  bool with_terms = false;
  double terms_rad[kNumAxisTerms] = {}, range_terms[2] = {};
  AxisFrame<double> frame;
  AxisFrameDerivatives frame_derivatives;
  bool fits[kNumTerms] = {};
  // The reading rows' layout (ReadingRows::jt): the block's size and each term's column
  // (TrackerBlock); FrameOf() gives the tracker's own (its terms at 7 + Term), FramesOf() the
  // network's.
  TrackerBlock block;
};
TrackerFrame FrameOf(const NetworkTracker& tracker, const TrackerTheta& theta);

// One reading's whitened residuals and their derivatives over its tracker's parameters in the
// layout of its frame's block (the 7: deg, length unit, deg; then the block's terms per arcsec,
// length unit and ppm, a term the tracker does not fit a zero column) and its target's position.
struct ReadingRows {
  int rows = 2;
  double r[3], jt[3][kMaxTrackerParameters], jx[3][3];
  // Zeroes the third row of a reading without a range, so that products stay 3-row fixed-size.
  void PadToThreeRows() {
    if (rows == 3) return;
    r[2] = 0.0;
    for (double& v : jt[2]) v = 0.0;
    for (double& v : jx[2]) v = 0.0;
  }
};
// `o` is the reading's solver data (SolverObservation()); x the target in the site frame.
int LineariseReading(const TrackerFrame& f, const PointingObservation& o, const Eigen::Vector3d& x,
                     ReadingRows* out, bool jacobians);

// What one linearisation of the network gives: the reduced system S d_theta = b over the
// trackers (damped by lambda), the cost, and per target what its back-substitution needs
// (L L^T = its damped block V, c = L^-1 g_x; per observation Y = L^-1 W, in observation order).
// The trackers' blocks are of n = TrackerBlockSize() each (the block's terms a tracker does not
// fit are held: their rows and columns of s are those of the identity, their b 0).
struct SchurSystem {
  int n = 7;
  Eigen::MatrixXd s;
  Eigen::VectorXd b;
  double cost = 0.0;
  std::vector<Eigen::Matrix3d> l;
  std::vector<Eigen::Vector3d> c;
  // Y of reading i, 3 x n column-major at 3 n i (168 bytes a reading of 7: one buffer, swapped on).
  std::vector<double> y;
  template <int N>
  Eigen::Map<Eigen::Matrix<double, 3, N>> Y(int i) {
    return Eigen::Map<Eigen::Matrix<double, 3, N>>(y.data() + 3 * N * static_cast<size_t>(i));
  }
  template <int N>
  Eigen::Map<const Eigen::Matrix<double, 3, N>> Y(int i) const {
    return Eigen::Map<const Eigen::Matrix<double, 3, N>>(y.data() + 3 * N * static_cast<size_t>(i));
  }
};

// What a solve leaves for the covariance: its last system, the undamped least-squares
// linearisation at its solution when `at_solution` (NetworkCovariance() then takes it as it is),
// else only memory (the readings' blocks' pages are written once: a fresh MB costs 1-2 ms).
struct SolveMemory {
  SchurSystem system;
  bool at_solution = false;
};

// The solves' tolerance, in sigmas of every parameter (the Newton decrement's square root: it
// bounds each parameter's remaining error in units of its own sigma).
constexpr double kStepTolerance = 1e-2;

struct SchurProblem {
  const Network* network;
  const NetworkLayout* layout;
  const std::vector<PointingObservation>* observations;  // SolverObservations()
  const ceres::LossFunction* loss = nullptr;             // null: none
  int num_threads = 1;
  TrackerBlock block;  // TrackerBlockOf()
  const PointingObservation& reading(int i) const { return (*observations)[i]; }
};

// Calls f(std::integral_constant<int, N>()) for the block size n = N in [7, 13]: the solver's
// fixed-size kernels, one per size.
template <typename F>
void WithBlockSize(int n, F&& f) {
  switch (n) {
    case 7:
      return f(std::integral_constant<int, 7>());
    case 8:
      return f(std::integral_constant<int, 8>());
    case 9:
      return f(std::integral_constant<int, 9>());
    case 10:
      return f(std::integral_constant<int, 10>());
    case 11:
      return f(std::integral_constant<int, 11>());
    case 12:
      return f(std::integral_constant<int, 12>());
    default:
      return f(std::integral_constant<int, kMaxTrackerParameters>());
  }
}

// theta += the tracker's step in the block's layout (its segment of d at `offset`).
void AddTrackerStep(const TrackerBlock& block, const Eigen::VectorXd& d, int offset,
                    TrackerTheta* theta);

// SolverObservation() of every observation, on up to num_threads threads.
std::vector<PointingObservation> SolverObservations(const Network& network, int num_threads);

// Linearises at (theta, x); with `loss` the readings are weighted by rho'. Throws eocal::Error
// naming a target whose block is singular.
void BuildSchurSystem(const SchurProblem& p, const std::vector<TrackerFrame>& frames,
                      const std::vector<TargetBlock>& x, double lambda, SchurSystem* out);
// Each tracker's frame at its parameters.
std::vector<TrackerFrame> FramesOf(const Network& network, const std::vector<TrackerTheta>& theta);

ceres::LossFunction* MakeLoss(const NetworkOptions& options);  // null for none

// Solves from the initial values in place with the solver above, until its step is below
// `step_tolerance` sigma (the Newton decrement); fills the solve's fields.
void SolveNetworkSchur(const Network& network, const NetworkOptions& options,
                       const NetworkLayout& layout,
                       const std::vector<PointingObservation>& observations,
                       std::vector<TrackerTheta>* theta, std::vector<TargetBlock>* targets,
                       SolveMemory* memory, NetworkResult* result,
                       double step_tolerance = kStepTolerance);

}  // namespace internal
}  // namespace eocal

#endif  // EOCAL_SRC_NETWORK_NETWORK_SCHUR_H_
