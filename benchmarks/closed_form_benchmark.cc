// The closed form (eqs. 2-5) against n, next to Eigen::umeyama on the same points.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <map>
#include <random>

#include "eocal/closed_form.h"
#include "eocal/rotation.h"

namespace {

struct Points {
  Eigen::Matrix3Xd gimbal, local;
  Eigen::VectorXd weights;
};

const Points& MakePoints(int n) {
  static std::map<int, Points> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  std::mt19937 rng(n);
  std::uniform_real_distribution<double> u(-1000.0, 1000.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  const Eigen::Matrix3d r = eocal::RotationFromEulerXyz({0.3, -0.5, 40.0});
  const Eigen::Vector3d t(0.1, -0.2, 0.3);
  Points p;
  p.gimbal.resize(3, n);
  p.local.resize(3, n);
  p.weights = Eigen::VectorXd::Ones(n);
  for (int i = 0; i < n; ++i) {
    p.gimbal.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
    p.local.col(i) =
        r * (p.gimbal.col(i) + t) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  return cache[n] = p;
}

void BM_ClosedForm(benchmark::State& state) {
  const Points& p = MakePoints(static_cast<int>(state.range(0)));
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  for (auto _ : state) {
    eocal::AlignPointSets(eocal::ClosedFormOptions(), p.gimbal, p.local, p.weights, &r, &t,
                          nullptr);
    benchmark::DoNotOptimize(r.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_EigenUmeyama(benchmark::State& state) {
  const Points& p = MakePoints(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    Eigen::Matrix4d m = Eigen::umeyama(p.gimbal, p.local, false);
    benchmark::DoNotOptimize(m.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

BENCHMARK(BM_ClosedForm)->RangeMultiplier(10)->Range(10, 1000000);
BENCHMARK(BM_EigenUmeyama)->RangeMultiplier(10)->Range(10, 1000000);

}  // namespace
