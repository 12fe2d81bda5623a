#include "eocal/statistics.h"

#include <algorithm>
#include <cmath>

namespace eocal {
namespace {

// P(a, x) by its series (x < a + 1) or Q(a, x) by Lentz's continued fraction (Numerical Recipes,
// sec. 6.2), both to double precision.
double GammaSeries(double a, double x) {
  double sum = 1.0 / a, term = sum;
  for (int n = 1; n < 10000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * 1e-16) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

double GammaContinuedFraction(double a, double x) {
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double RegularizedGammaP(double a, double x) {
  if (!(x > 0.0)) return 0.0;
  return x < a + 1.0 ? GammaSeries(a, x) : 1.0 - GammaContinuedFraction(a, x);
}

double ChiSquareCdf(double x, double k) { return RegularizedGammaP(0.5 * k, 0.5 * x); }

double ChiSquareQuantile(double p, double k) {
  // Bisection on the CDF, bracketed around the Wilson-Hilferty approximation.
  double lo = 0.0, hi = k + 10.0 * std::sqrt(2.0 * k) + 100.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquareCdf(mid, k) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

GlobalTest GlobalVarianceTest(double variance_factor, int redundancy, double alpha) {
  GlobalTest t;
  t.alpha = alpha;
  t.redundancy = redundancy;
  if (redundancy <= 0) return t;
  t.statistic = variance_factor * redundancy;
  t.lower = ChiSquareQuantile(0.5 * alpha, redundancy);
  t.upper = ChiSquareQuantile(1.0 - 0.5 * alpha, redundancy);
  t.accepted = t.statistic >= t.lower && t.statistic <= t.upper;
  return t;
}

double NormalUpperQuantile(double p) {
  // Newton's method on log Q(x), Q(x) = erfc(x / sqrt 2) / 2, from an asymptotic start; converges
  // in a few steps for any p (the logarithm keeps tiny tails accurate).
  if (!(p > 0.0 && p < 1.0)) return std::nan("");
  if (p > 0.5) return -NormalUpperQuantile(1.0 - p);
  const double t = std::sqrt(-2.0 * std::log(p));
  double x = t - (2.515517 + 0.802853 * t + 0.010328 * t * t) /
                     (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t);
  const double log_p = std::log(p);
  for (int k = 0; k < 50; ++k) {
    const double q = 0.5 * std::erfc(x / std::sqrt(2.0));
    if (!(q > 0.0)) break;
    const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI);
    // d log Q / dx = -pdf / Q.
    const double step = (std::log(q) - log_p) / (pdf / q);
    x += step;
    if (std::abs(step) < 1e-15 * std::max(1.0, std::abs(x))) break;
  }
  return x;
}

WTestCritical WTestCriticalValue(double alpha, int num_tests, double power) {
  WTestCritical c;
  c.alpha = alpha;
  c.num_tests = std::max(1, num_tests);
  c.power = power;
  // 1 - (1 - alpha)^(1/n) without cancellation: -expm1(log1p(-alpha) / n).
  c.alpha_single = -std::expm1(std::log1p(-alpha) / c.num_tests);
  c.critical_value = NormalUpperQuantile(0.5 * c.alpha_single);
  c.delta0 = c.critical_value + NormalUpperQuantile(1.0 - power);  // 3.29 + 0.84 = 4.13 (Baarda)
  return c;
}

}  // namespace eocal
