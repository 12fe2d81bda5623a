// Statistical tests of a least-squares fit (docs/statistics.md): the global test of the a
// posteriori variance factor against the chi-square distribution, and Baarda's w-test with its
// reliability measures (critical value, non-centrality, minimal detectable bias).
#ifndef EOCAL_STATISTICS_H_
#define EOCAL_STATISTICS_H_

namespace eocal {

// The regularized lower incomplete gamma function P(a, x) (a > 0, x >= 0).
double RegularizedGammaP(double a, double x);
// The chi-square CDF with k degrees of freedom, and its quantile (0 < p < 1).
double ChiSquareCdf(double x, double k);
double ChiSquareQuantile(double p, double k);

// The global (overall model) test: with redundancy r and sigma0^2 the a posteriori variance factor,
// T = r sigma0^2 follows chi-square(r) when the a priori sigmas are right and the model holds.
// Two-sided at significance alpha: accepted when lower <= T <= upper.
struct GlobalTest {
  double alpha = 0.05;
  int redundancy = 0;
  double statistic = 0.0;  // r sigma0^2 (the sum of squared whitened residuals)
  double lower = 0.0;      // chi-square quantile alpha/2
  double upper = 0.0;      // chi-square quantile 1 - alpha/2
  bool accepted = true;
};
GlobalTest GlobalVarianceTest(double variance_factor, int redundancy, double alpha);

// The standard normal upper quantile: x with P(Z > x) = p (0 < p < 1), accurate to ~1e-14
// relative also for tiny p (1e-300).
double NormalUpperQuantile(double p);

// Baarda's w-test of each residual component (data snooping): w_i = e_i / (sigma_i sqrt(r_i)),
// e_i the least-squares residual, r_i its redundancy number, N(0, 1) when the observation has no
// blunder. `alpha` is the family-wise significance over `num_tests` components: each test is
// two-sided at alpha0 = 1 - (1 - alpha)^(1 / num_tests) (Sidak), so that a blunder-free survey
// of any size flags one or more components with probability alpha. A blunder of
// delta0 / sqrt(r_i) sigmas is found with probability `power` (the non-centrality
// delta0 = z(alpha0 / 2) + z(1 - power), Baarda 1968).
struct WTestCritical {
  double alpha = 0.001;  // family-wise
  int num_tests = 0;
  double alpha_single = 0.0;  // alpha0
  double critical_value = 0.0;
  double power = 0.8;
  double delta0 = 0.0;
};
WTestCritical WTestCriticalValue(double alpha, int num_tests, double power);

}  // namespace eocal

#endif  // EOCAL_STATISTICS_H_
