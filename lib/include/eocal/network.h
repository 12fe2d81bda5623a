// The network adjustment (docs/bundle.md): several trackers and the targets they look at in one
// least-squares problem. Each tracker has the 7 parameters of the rigid model (conventions.md) in
// its own local frame, the site frame shifted to its nominal position, and the axis and range
// terms it lists (CA NPAE TF TX RC RS, axis_terms.h); each target is a
// parameter block of 3 (site frame), with its survey position and sigma as a prior (a known
// target), or free (an unknown target, solved from the trackers that see it). The target blocks
// are eliminated by the Schur complement (Ceres' SPARSE_SCHUR, targets in the first elimination
// group), and so is the covariance: the trackers' joint covariance is marginal over the targets.
//
//   Network network;            // trackers, targets, observations (network_csv.h reads them)
//   NetworkOptions options;
//   NetworkResult result = AdjustNetwork(network, options);
#ifndef EOCAL_NETWORK_H_
#define EOCAL_NETWORK_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "eocal/calibration.h"
#include "eocal/calibration_record.h"
#include "eocal/observations.h"
#include "eocal/statistics.h"
#include "eocal/types.h"

namespace eocal {

struct NetworkTracker {
  std::string name;
  // Its nominal position in the site frame (east, north, up; length unit): the origin of its
  // local frame.
  Eigen::Vector3d nominal_in_site = Eigen::Vector3d::Zero();
  // The rotation of the site frame's axes into the tracker's local frame: the identity for a flat
  // site frame; with a WGS84 site (ReadNetwork()'s `site`), the tracker's own East-North-Up
  // (the frames of two points on the ellipsoid differ by their meridians' and verticals' angle).
  // A site point X is at local_from_site (X - nominal_in_site) in the tracker's local frame.
  Eigen::Matrix3d local_from_site = Eigen::Matrix3d::Identity();
  AzimuthConvention convention = AzimuthConvention::kNorthClockwise;
  double sigma_arcsec = 2.0;   // a gimbal angle reading, on the sky
  double sigma_range = 0.005;  // a laser range (length unit)
  // The axis and range terms fitted with its 7 parameters (CA NPAE TF TX RC RS; the axis terms
  // north_cw only), each from 0; the terms it does not list are 0. First-order terms are not
  // terms of a network (ReadNetwork() and AdjustNetwork() refuse them).
  TermSet terms;
};

// The number of tracker parameters: its 7, then its terms in Term order (CA ... RS), the order of
// its block in NetworkResult::tracker_covariance and NetworkCalibration::tracker_covariance.
int NumTrackerParameters(const NetworkTracker& tracker);
// The tracker's terms in Term order (its block's order after the 7 parameters).
std::vector<int> TrackerTermIds(const NetworkTracker& tracker);
// The offset of tracker k's block in the trackers' joint covariance.
int TrackerParameterOffset(const std::vector<NetworkTracker>& trackers, int k);
// The name of each row of the trackers' joint covariance: "TRACKER.roll", ...,
// "TRACKER.pitch_offset", then "TRACKER.CA" ... for its terms (network.json's
// tracker_covariance_names, Python's adjust()).
std::vector<std::string> TrackerParameterNames(const std::vector<NetworkTracker>& trackers);
// Why `terms` cannot be a network tracker's with `convention` (empty: they can): a first-order
// term, or an axis term with the x_ccw convention.
std::string NetworkTermsProblem(const TermSet& terms, AzimuthConvention convention);

struct NetworkTarget {
  std::string id;
  // A known target: its surveyed position in the site frame and its sigma per axis (0: exact,
  // held), or with sigma_vertical > 0 its horizontal sigma per axis (east, north) and its
  // vertical one (up: the site frame's, which a target within a few km shares to 0.02 deg).
  // An unknown one has neither.
  bool known = false;
  Eigen::Vector3d surveyed_in_site = Eigen::Vector3d::Zero();
  double sigma = 0.0;
  double sigma_vertical = 0.0;  // 0: as `sigma`
  // The sigmas along the site frame's axes (east, north, up).
  Eigen::Vector3d SigmaInSite() const {
    return {sigma, sigma, sigma_vertical > 0.0 ? sigma_vertical : sigma};
  }
};

struct NetworkObservation {
  int tracker = 0;  // index into Network::trackers
  int target = 0;   // index into Network::targets
  double gimbal_az_deg = 0.0, gimbal_el_deg = 0.0;
  double gimbal_range = std::nan("");  // NaN: not measured
  double weight = 1.0;
  // 1, or 2 (plunged: the gimbal reads az + 180, 180 - el - 2d for the same direction; its
  // elevation in [90, 270]). The rigid model's ray u(a, e + d) is the same for both; with terms,
  // the rigorous direction of the reading as it is (CA's effect turns sign on face 2).
  int face = 1;
  int source_line = 0;  // for messages
};

struct Network {
  std::vector<NetworkTracker> trackers;
  std::vector<NetworkTarget> targets;
  std::vector<NetworkObservation> observations;
  std::string source_name;  // for messages
  std::string length_unit = "m";
};

struct NetworkOptions {
  // kSchur: eocal's own Levenberg-Marquardt with analytic Jacobians, each target eliminated as
  // it is linearised (network_schur.cc); kCeres: the straightforward Ceres formulation (one
  // autodiff residual block per reading, the targets as parameter blocks, SPARSE_SCHUR), the
  // benchmark's baseline. The same minimum.
  enum class Solver { kSchur, kCeres };
  Solver solver = Solver::kSchur;
  LossType loss = LossType::kNone;  // on the readings and the survey priors
  double loss_scale = 3.0;          // in sigmas of the whitened residuals
  int max_iterations = 100;
  int num_threads = 1;
  double global_test_alpha = 0.05;
  // The one outlier verdict (docs/statistics.md), as calibrate's: with a robust loss, a reading
  // whose largest whitened component over the robust scale (at least 1) is beyond Baarda's
  // critical value is an outlier; with refit_without_outliers the outliers are left out and the
  // rest refitted by least squares until the set is stable (up to 3 rounds), and the covariance,
  // the global test and the w-tests are the refit's. A flagged reading the network cannot do
  // without (an unknown target's second tracker, a tracker's third known target) stays in the
  // fit, an outlier kept. The critical value is family-wise at w_test_alpha over every tested
  // component: the readings' and the known targets' priors (a mis-surveyed target is named so).
  bool refit_without_outliers = true;
  double w_test_alpha = 0.001;
  double test_power = 0.8;
};

struct NetworkTrackerResult {
  Calibration calibration;  // in the tracker's local frame, with its terms' values
  // Marginal over the targets, in ParameterIndex units (deg, length unit), scaled by the
  // variance factor as the single-tracker refinement's is.
  ParameterMatrix covariance = ParameterMatrix::Zero();
  // Of the 7 parameters then the tracker's terms (NumTrackerParameters(); the terms in their
  // units: arcsec, length unit, ppm); the terms' values and sigmas in Term order.
  Eigen::MatrixXd covariance_with_terms;
  std::vector<TermEstimate> terms;
  int num_observations = 0;
  double sky_rms_arcsec = 0.0;
};

struct NetworkTargetResult {
  Eigen::Vector3d position_in_site = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // length unit^2
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();       // from the surveyed position (known)
  int num_observations = 0;
  // A known target with a sigma whose prior is in the final fit: the w-test of its prior (its
  // largest component) and that component's redundancy number; NaN otherwise. mis_surveyed:
  // the one outlier verdict on its survey (NetworkOptions: the prior is classified as a reading
  // is, and left out of the refit when the target's readings determine it; or its |w| is
  // beyond the critical value, NetworkResult::w_test).
  double w = std::nan("");
  double redundancy = std::nan("");
  bool mis_surveyed = false;
  bool prior_in_fit = false;
};

// One reading's residual at the solution, as calibrate's (residuals.h): the target's direction
// minus the reading's through the model (azimuth on the sky, elevation; arcsec), the laser range
// minus the target's distance (length unit; NaN without one); and the RMS of its whitened
// components (in sigmas).
// Baarda's w-test of the final least-squares fit (the component of largest |w|) and the smallest
// redundancy number of its components, NaN when not computed (a reading out of the fit, or a
// robust fit without the refit), with its reliability as calibrate's (residuals.h): the minimal
// detectable bias of its angles (the larger, arcsec on the sky) and of its range (length unit)
// at NetworkOptions::test_power, and its bias-to-noise ratio; the one outlier verdict
// (NetworkOptions); masked: weight 0.
struct NetworkReadingResidual {
  double az_arcsec = 0.0, el_arcsec = 0.0;
  double range = std::nan("");
  double whitened_rms = 0.0;
  double w = std::nan("");
  double redundancy = std::nan("");
  double mdb_arcsec = std::nan(""), mdb_range = std::nan(""), bnr = std::nan("");
  bool outlier = false;
  bool in_fit = false;  // in the final fit (an outlier out of it, or kept)
  bool masked = false;
};

struct NetworkResult {
  std::vector<NetworkTrackerResult> trackers;
  std::vector<NetworkReadingResidual> readings;  // one per observation (masked: zeros)
  std::vector<NetworkTargetResult> targets;
  LossType loss = LossType::kNone;  // the options' (the classification's, before the refit)
  // The trackers' joint covariance, NumTrackerParameters() per tracker in their order (7 each
  // without terms), marginal over the targets.
  Eigen::MatrixXd tracker_covariance;
  int num_residuals = 0;
  int redundancy = 0;
  double variance_factor = 0.0;
  GlobalTest global_test;
  // The outlier verdict (NetworkOptions): the critical value shared by the classification, the
  // readings' w-tests and the priors'; the robust scale of the classification (NaN without
  // one); the readings flagged (out of the fit, or kept in it) and the mis-surveyed targets.
  WTestCritical w_test;
  double robust_scale = std::nan("");
  int num_outliers = 0, num_outliers_kept = 0, num_mis_surveyed = 0;
  bool tests_computed = false;  // the w-tests (not under a robust loss without the refit)
  // Under the loss 'none', more than 3 and 0.5% of the readings flagged and kept: the fit is
  // pulled by blunders (calibrate's rule), and no tracker's calibration is usable.
  bool residuals_look_non_normal = false;
  std::vector<std::string> warnings;
  int num_iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  bool converged = false;
  std::string termination;
  double seconds = 0.0;
  // Of its phases: the initial values (each tracker's refinement, the targets' intersections),
  // the solve, the covariance.
  double initial_seconds = 0.0, solve_seconds = 0.0, covariance_seconds = 0.0;
};

// Throws eocal::Error when the network is not determined, naming each cause block by block: an
// unknown target seen by one tracker without a range, or by none; a tracker with fewer than 3
// observations of known targets (its initial guess and datum); an observation out of range.
NetworkResult AdjustNetwork(const Network& network, const NetworkOptions& options);

// Why the network's result is not one to use (empty when it is): not converged, under the loss
// 'none' pulled by blunders (NetworkResult::residuals_look_non_normal), or its residuals more
// than RefineSummary::kMaxUsableSigma0 times the a priori sigmas (calibrate's rule). Every
// tracker's record says so (TrackerRecord()), and `eocal adjust` exits 4.
std::vector<std::string> NetworkUnusableReasons(const NetworkResult& result);

// The record of tracker k's result in the calibrate JSON schema (calibration_json.h), so that
// `eocal apply` and Python read it as any calibration: its verdict (NetworkUnusableReasons()),
// the network's solve and tests as the refinement's account (the counts of outliers and masked
// readings the tracker's), the predicted pointing error from its covariance at its targets, the
// paper's RMS and, with `include_residuals`, each of its readings' residual as calibrate's
// (residuals.h; the network's verdict, w-test and redundancy) with the target's id.
CalibrationRecord TrackerRecord(const Network& network, const NetworkResult& result, int k,
                                bool include_residuals = false);

// Tracker k's readings as one survey's observations (observations.h): the adjusted targets'
// positions in its local frame as their references, the targets' ids as theirs.
ObservationSet TrackerObservations(const Network& network, const NetworkResult& result, int k);

// What locating with an adjusted network needs (`eocal apply --network`): each tracker (nominal
// position, convention, a priori sigmas), its calibration and the trackers' joint covariance.
struct NetworkCalibration {
  std::vector<NetworkTracker> trackers;
  std::vector<Calibration> calibrations;
  // NumTrackerParameters() per tracker: ParameterIndex order and units, then its terms'.
  Eigen::MatrixXd tracker_covariance;
  std::string length_unit = "m";
  // The index of the tracker named `name`, or -1.
  int TrackerIndex(const std::string& name) const;
};
NetworkCalibration NetworkCalibrationOf(const Network& network, const NetworkResult& result);

// One reading of a target to locate.
struct NetworkReading {
  int tracker = 0;  // index into NetworkCalibration::trackers
  double gimbal_az_deg = 0.0, gimbal_el_deg = 0.0;
  double gimbal_range = std::nan("");  // NaN: not measured
  int face = 1;                        // as NetworkObservation's
};

struct Intersection {
  Eigen::Vector3d position_in_site = Eigen::Vector3d::Zero();
  // The readings' noise (the trackers' a priori sigmas) and the calibrations' covariance
  // propagated (marginal over the network's targets, correlated between trackers): the total.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d covariance_from_readings = Eigen::Matrix3d::Zero();
  int num_readings = 0, num_trackers = 0;
  double rms_whitened = 0.0;  // of the readings' residuals, in sigmas
};

// The point the readings see, by least squares (the classic intersection with angles only; with
// ranges all combined; one tracker with a range is its localisation). Throws eocal::Error when
// the readings do not determine it: none, or one tracker without a range.
Intersection IntersectReadings(const NetworkCalibration& network,
                               const std::vector<NetworkReading>& readings);

// A simulated site with a known truth, for tests, studies and the docs: trackers on a circle about
// the site origin (one tracker at the origin), targets spread over the azimuth circle at ranges
// from the origin, every tracker reading every target `sightings` times.
struct SiteSimulationOptions {
  int num_trackers = 3;
  int num_targets = 60;
  double known_fraction = 1.0 / 3.0;  // the first round(F N) targets are known (surveyed)
  double target_sigma = 0.02;         // survey error per axis of a known target (length unit)
  double tracker_radius = 200.0;      // trackers' distance from the site origin
  double min_range = 100.0, max_range = 1500.0;  // targets' distance from the origin
  double min_el_deg = -2.0, max_el_deg = 20.0;   // seen from the origin
  double angle_noise_arcsec = 2.0;               // on the sky
  double range_noise = 0.005;
  bool ranges = true;
  // Gross reading errors, as one survey's (simulate.h): this fraction of the readings gets an
  // error of up to outlier_size_deg in azimuth and elevation (uniform in [size/4, size], random
  // sign), drawn from a stream of its own (a site without them is the same as before).
  double outlier_fraction = 0.0;
  double outlier_size_deg = 1.0;
  // Readings of each target by each tracker, each with its own noise (repeated sightings of one
  // position: `eocal calibrate --targets`), in [1, 100].
  int sightings = 1;
  // The trackers' axis and range terms (Term CA ... RS, the value in its unit: arcsec, length
  // unit, ppm): every tracker's truth has them, and every tracker lists them (trackers.csv's
  // `terms`) so that the adjustment fits them. None: the 7-parameter site as before.
  std::vector<std::pair<int, double>> terms;
  std::uint64_t seed = 1;
  // False, with what is wrong and the fix in *error, for options that make no site (every front
  // end checks them so: `eocal simulate --num_trackers`, eocal.simulate_site()).
  bool IsValid(std::string* error) const;
  bool TermsValid() const;  // of IsValid(): the terms
};

struct SimulatedSite {
  Network network;
  std::vector<Calibration> truth;             // per tracker, in its local frame
  std::vector<Eigen::Vector3d> true_targets;  // site frame
  std::vector<char> is_outlier;               // per observation: it got a gross error
};

SimulatedSite SimulateSite(const SiteSimulationOptions& options);

}  // namespace eocal

#endif  // EOCAL_NETWORK_H_
