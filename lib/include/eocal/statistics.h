// Statistical tests of a least-squares fit (docs/statistics.md): the global test of the a
// posteriori variance factor against the chi-square distribution.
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

}  // namespace eocal

#endif  // EOCAL_STATISTICS_H_
