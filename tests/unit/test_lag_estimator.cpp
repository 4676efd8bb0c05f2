// The robot's lag of (2.45) identified from commanded and measured joints (robot/lag_estimator):
// on the exact discrete model with encoder noise it finds lag and delay; on the simulated cell (the drives behind the CANopen master,
// encoder counts) the mission's first joint move identifies 0.05, 0.1 and 0.2 s within 20 %;
// a step allocates nothing. Prints [lag] lines (docs/results/force.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "base/heap.hpp"
#include "robot/lag_estimator.hpp"
#include "servo/moves.hpp"
#include "support/sim_harness.hpp"

namespace vgfc {
namespace {

// A joint move of the mission's kind (cosine profile) from q0 toward a random goal.
JointMove randomMove(const Joints& q0, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  Joints goal = q0;
  for (int j = 0; j < 6; ++j) goal[j] += u(gen);
  JointMove m;
  m.plan(q0, goal, irb2000Limits(), JointMoveLimits{0.25, 0.0, 0.5});
  return m;
}

TEST(LagEstimator, FindsLagAndDelayOfTheExactModelDespiteEncoderNoise) {
  // q_{k+1} = a q_k + (1 - a) u_{k-d}, plus white noise of 1e-4 rad on the reading.
  const double h = 0.004;
  for (double lag : {0.05, 0.1, 0.2}) {
    for (int delay = 0; delay < kLagDelays; ++delay) {
      std::mt19937 gen(7 + delay);
      std::normal_distribution<double> noise(0.0, 1e-4);
      const JointMove move = randomMove(Joints::Zero(), 11 + delay);
      LagEstimator est(LagEstimatorSettings{}, h);
      est.reset(Joints::Zero());
      const double a = std::exp(-h / lag);
      Joints q = Joints::Zero();
      std::array<Joints, kLagDelays> sent;
      sent.fill(Joints::Zero());
      for (int k = 0; k * h < move.duration() + 1.0; ++k) {
        Joints q_seen = q;
        for (int j = 0; j < 6; ++j) q_seen[j] += noise(gen);
        const Joints u = move.at(k * h);
        est.step(u, q_seen);
        for (int i = kLagDelays - 1; i > 0; --i) sent[static_cast<std::size_t>(i)] = sent[static_cast<std::size_t>(i - 1)];
        sent[0] = u;
        q = a * q + (1.0 - a) * sent[static_cast<std::size_t>(delay)];
      }
      ASSERT_TRUE(est.identified());
      // A tick of delay and a little more lag look alike: the lag within 5 %, the delay within one.
      EXPECT_NEAR(est.lag(), lag, 0.05 * lag) << "delay " << delay;
      EXPECT_LE(std::abs(est.delayTicks() - delay), 1) << lag;
      std::printf("[lag] exact model, lag %.2f s, delay %d, 1e-4 rad encoder noise: identified %.4f s, delay %d\n", lag,
                  delay, est.lag(), est.delayTicks());
    }
  }
}

TEST(LagEstimator, TheSimulatedArmsLagFromItsFirstMove) {
  for (double lag : {0.05, 0.1, 0.2}) {
    double worst = 0.0;
    for (unsigned seed = 1; seed <= 2; ++seed) {
      sim::CellScene s = test::quietScene();
      s.robot_lag_s = lag;
      test::SimHarness hs;
      ASSERT_TRUE(hs.init(s));
      ASSERT_TRUE(hs.enable());
      hs.run(0.2);
      const double h = hs.period_ns * 1e-9;
      LagEstimator est(LagEstimatorSettings{}, h);
      est.reset(hs.joints.q_rad);
      const JointMove move = randomMove(hs.joints.q_rad, seed);
      const double t0 = hs.t();
      std::uint64_t allocations = 0;
      while (hs.t() < t0 + move.duration() + 0.5) {
        hs.q_cmd = move.at(hs.t() - t0);
        heap::Probe probe;
        est.step(hs.q_cmd, hs.joints.q_rad);
        allocations += probe.count();
        hs.tick();
      }
      EXPECT_EQ(allocations, 0u);
      ASSERT_TRUE(est.identified()) << lag;
      EXPECT_NEAR(est.lag(), lag, 0.2 * lag) << "seed " << seed;
      worst = std::max(worst, std::abs(est.lag() - lag) / lag);
      if (seed == 1)
        std::printf("[lag] simulated arm, lag %.2f s: identified %.4f s, delay %d tick(s), from a %.2f s joint move\n", lag,
                    est.lag(), est.delayTicks(), move.duration());
    }
    std::printf("[lag] simulated arm, lag %.2f s, seeds 1-2: worst error %.1f %%\n", lag, 100.0 * worst);
  }
}

}  // namespace
}  // namespace vgfc
