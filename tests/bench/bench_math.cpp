// Benchmarks of src/math: the pieces every servo step uses.
#include <benchmark/benchmark.h>

#include "math/pinv.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

namespace {
using namespace vgfc;

void BM_PseudoInverse12x6(benchmark::State& state) {
  Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 16, 6> j(12, 6);
  j.setRandom();
  for (auto _ : state) {
    PinvReport rep;
    auto p = pseudoInverse(j, PinvPolicy{}, &rep);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_PseudoInverse12x6);

void BM_ApplyScrew(benchmark::State& state) {
  Pose p = makePose(rotationFromAngleAxis(Vec3(0.1, 0.2, 0.3)), Vec3(1, 0, 1));
  Vec6 s;
  s << 0.1, 0.0, -0.05, 0.0, 0.0, 0.3;
  for (auto _ : state) {
    p = applyScrew(p, s, 0.004);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_ApplyScrew);
}  // namespace
