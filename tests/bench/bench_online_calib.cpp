// The on-line calibration's work per frame (calib/online_calibration): one observation of the
// gripper's four dots into a full window, i.e. the change test on its predictive residual, the
// fold of the oldest observation into the prior and one LM iteration over the 24 observations.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "calib/online_calibration.hpp"
#include "cell/thesis_cell.hpp"

namespace vgfc::calib {
namespace {

void BM_OnlineCalibrationAdd(benchmark::State& state) {
  const StereoRig rig = cell::defaultRig();
  std::array<Vec3, kOnlineMaxPoints> p{};
  const auto d = cell::gripperDots();
  for (int i = 0; i < kOnlineMaxPoints; ++i) p[static_cast<std::size_t>(i)] = d[static_cast<std::size_t>(i)];
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 0.2);
  std::vector<OnlineObservation> obs(256);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    OnlineObservation& o = obs[k];
    o.t_b_g = cell::pointingDown(Vec3(1.05 + 0.15 * u(rng), 0.1 * u(rng), 1.15 + 0.06 * u(rng)), 0.4 * u(rng));
    o.t_s = 0.033 * static_cast<double>(k);
    for (int i = 0; i < kOnlineMaxPoints; ++i) {
      const auto s = static_cast<std::size_t>(i);
      o.uv[s] = project(rig.cam[0], rig.T_c1_b * (o.t_b_g * p[s])) + Vec2(n(rng), n(rng));
      o.valid[s] = true;
    }
  }
  OnlineCameraPose est;
  est.configure(rig.cam[0], p, kOnlineMaxPoints, rig.T_c1_b, OnlineSettings{});
  for (int k = 0; k < kOnlineWindow; ++k) est.add(obs[static_cast<std::size_t>(k)]);
  std::size_t next = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.add(obs[next]));
    next = (next + 1) % obs.size();
  }
}
BENCHMARK(BM_OnlineCalibrationAdd);

}  // namespace
}  // namespace vgfc::calib
