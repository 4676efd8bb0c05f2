// The models of the force tests (hal/sim): the exact first-order lag (math/filters.hpp), the
// Cartesian robot of (2.45), the board contact of (2.46) with Coulomb friction and stick-slip,
// and the force sensor (JR3 filter channels, noise, bias, saturation).
#include <gtest/gtest.h>

#include <cmath>

#include "support/cartesian_robot.hpp"
#include "support/random.hpp"
#include "hal/sim/contact.hpp"
#include "hal/sim/force_sensor_model.hpp"
#include "math/filters.hpp"

namespace vgfc {
namespace {

TEST(FirstOrderLag, StepResponseIsExactAtEverySample) {
  const double tau = 0.1, h = 0.004;
  FirstOrderLag<double> lag(tau, h);
  for (int k = 1; k <= 200; ++k) {
    const double y = lag.step(1.0);
    EXPECT_NEAR(y, 1.0 - std::exp(-k * h / tau), 1e-13) << k;
  }
}

TEST(FirstOrderLag, PiecewiseConstantInputMatchesFineIntegration) {
  // Exact for an input held over each step: compare with RK4 at 1000 substeps per step.
  const double tau = 0.05, h = 0.01;
  FirstOrderLag<Vec3> lag(tau, h, Vec3(0.1, -0.2, 0.3));
  Vec3 y = Vec3(0.1, -0.2, 0.3);
  for (int k = 0; k < 100; ++k) {
    const Vec3 u(std::sin(0.3 * k), std::cos(0.2 * k), 1.0);
    const int n = 1000;
    const double dt = h / n;
    for (int i = 0; i < n; ++i) {
      auto f = [&](const Vec3& x) -> Vec3 { return (u - x) / tau; };
      const Vec3 k1 = f(y), k2 = f(y + 0.5 * dt * k1), k3 = f(y + 0.5 * dt * k2), k4 = f(y + dt * k3);
      y += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    lag.step(u);
    EXPECT_LT((lag.value() - y).norm(), 1e-12) << k;
  }
}

TEST(FirstOrderLag, VariableStepAndPassThroughAndCutoff) {
  FirstOrderLag<double> a(0.2, 0.01), b(0.2, 0.01);
  for (int k = 0; k < 10; ++k) a.step(2.0);
  b.step(2.0, 0.1);
  EXPECT_NEAR(a.value(), b.value(), 1e-13);
  FirstOrderLag<double> pass(0.0, 0.01);
  EXPECT_EQ(pass.step(3.5), 3.5);
  EXPECT_NEAR(lagTimeConstant(125.0), 1.0 / (2.0 * M_PI * 125.0), 1e-15);
  EXPECT_EQ(FirstOrderLag<double>::fromCutoff(0.0, 0.01).pole(), 0.0);
}

TEST(CartesianRobot, FollowsAVelocityRampWithTheLagOf245) {
  // (2.45): a ramp of set-points at speed v is followed with the steady lag v T_rob.
  const double t_rob = 0.1, h = 0.004, v = 0.02;
  sim::CartesianRobot robot(t_rob, h / 8, Vec3::Zero());
  Vec3 sp = Vec3::Zero();
  for (int k = 0; k < 1000; ++k) {  // 4 s = 40 T_rob
    sp.x() += v * h;
    robot.command(sp);
    for (int i = 0; i < 8; ++i) robot.advance();
  }
  // Set-points held over each tick: x_{k+1} = a x_k + (1 - a) s_k with s_k = v h (k + 1) has the
  // steady lag c = v h a / (1 - a), a = exp(-h / T_rob) (about v (T_rob - h / 2)).
  const double a = std::exp(-h / t_rob);
  EXPECT_NEAR(sp.x() - robot.position().x(), v * h * a / (1.0 - a), 1e-12);
  EXPECT_NEAR(robot.velocity().x(), v, v * 0.03);
  EXPECT_EQ(robot.position().y(), 0.0);
}

sim::ContactConfig contactConfig() {
  sim::ContactConfig c;
  c.stiffness_n_per_m = 400.0;
  c.lateral_stiffness_n_per_m = 1000.0;
  c.mu_static = 0.4;
  c.mu_kinetic = 0.25;
  c.stick_speed_m_s = 0.005;
  return c;
}

TEST(BoardContact, SpringOf246) {
  const force::BoardPlane plane{0.05, -0.02, 1.0};
  sim::BoardContact c(contactConfig(), plane);
  const Vec3 above(0.9, 0.1, plane.height(0.9, 0.1) + 1e-4);
  c.update(above, Vec3::Zero());
  EXPECT_FALSE(c.inContact());
  EXPECT_EQ(c.forceOnTool().norm(), 0.0);
  for (double depth : {1e-4, 2.5e-3, 5e-3}) {
    sim::BoardContact d(contactConfig(), plane);
    d.update(Vec3(0.9, 0.1, plane.height(0.9, 0.1) - depth), Vec3::Zero());
    EXPECT_TRUE(d.inContact());
    EXPECT_NEAR(d.normalForce(), 400.0 * depth, 1e-9);  // 1 N per 2.5 mm (thesis 2.4)
    EXPECT_NEAR(d.tip().z(), plane.height(0.9, 0.1), 1e-12);  // the visible tip is on the board
  }
}

// The felt's sphere (radius r) on a tilted board: a pen on the normal touches at its end P, as
// a point tip; a vertical pen on a board tilted by phi touches r sin(phi) up the slope and
// r (1 - cos(phi)) above P, and it is in contact exactly when the sphere's centre is nearer the
// board than r (the geometry, independent of the spring).
TEST(BoardContact, TiltedPenTouchesOnItsTipSphere) {
  for (double tilt_deg : {0.0, 20.0, 30.0}) {
    const double phi = tilt_deg * M_PI / 180.0, r = 0.003;
    const force::BoardPlane plane{0.0, std::tan(phi), 1.2};
    sim::ContactConfig cfg = contactConfig();
    cfg.tip_radius_m = r;
    const Vec3 n = plane.upNormal();
    const Vec3 p(1.0, 0.05, plane.height(1.0, 0.05));
    sim::BoardContact c(cfg, plane);
    EXPECT_LT((c.touchPoint(p, n) - p).norm(), 1e-15);
    const Vec3 up(0, 0, 1);
    const Vec3 touch = c.touchPoint(p, up);
    EXPECT_NEAR(touch.y() - p.y(), r * std::sin(phi), 1e-12);  // up the slope (+y)
    EXPECT_NEAR(touch.x(), p.x(), 1e-15);
    EXPECT_NEAR(touch.z() - p.z(), r * (1.0 - std::cos(phi)), 1e-12);
    // In contact iff the centre P + r a is nearer the board than r, for any axis.
    test::Rng rng(1810 + static_cast<unsigned>(tilt_deg));
    for (int i = 0; i < 200; ++i) {
      const Vec3 a = (n + 0.6 * rng.unitVector()).normalized();
      const Vec3 q = p + Vec3(rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), rng.uniform(-0.004, 0.004));
      const double centre_distance = plane.distanceAbove(q + r * a);
      if (std::abs(centre_distance - r) < 1e-7) continue;
      sim::BoardContact d(cfg, plane);
      d.update(q, Vec3::Zero(), a);
      EXPECT_EQ(d.inContact(), centre_distance < r) << i;
      if (d.inContact()) {
        EXPECT_NEAR(plane.distanceAbove(d.tip()), 0.0, 1e-12);  // the ink's point is on the board
        // The spring of (2.46) at the sphere's touch point.
        EXPECT_NEAR(d.normalForce(), cfg.stiffness_n_per_m * (plane.height(d.tip()) - d.touchPoint(q, a).z()), 1e-9);
      }
    }
  }
}

TEST(BoardContact, SticksUntilStaticFrictionThenSlidesAtKineticFriction) {
  const force::BoardPlane plane{0.0, 0.0, 1.0};
  sim::BoardContact c(contactConfig(), plane);
  const double depth = 5e-3;  // F = 2 N
  Vec3 p(0.9, 0.0, 1.0 - depth);
  c.update(p, Vec3::Zero());
  ASSERT_TRUE(c.inContact());
  // Stuck: the drag grows with the bend, k_t per metre, up to mu_s F = 0.8 N (0.8 mm).
  const double v = 0.02;  // fast: no re-sticking
  double max_drag = 0.0;
  for (int i = 1; i <= 100; ++i) {
    p.x() = 0.9 + i * 1e-5;
    c.update(p, Vec3(v, 0, 0));
    if (i * 1e-5 < 0.79e-3) {
      EXPECT_TRUE(c.sticking()) << i;
      EXPECT_NEAR(c.forceOnTool().x(), -1000.0 * i * 1e-5, 1e-9);
    }
    max_drag = std::max(max_drag, -c.forceOnTool().x());
  }
  EXPECT_LE(max_drag, 0.4 * 2.0 + 1e-9);
  EXPECT_FALSE(c.sticking());
  EXPECT_EQ(c.slipCount(), 1);
  // Sliding: the drag is mu_k F and the tip trails by mu_k F / k_t.
  for (int i = 0; i < 500; ++i) {
    p.x() += v * 1e-4;
    c.update(p, Vec3(v, 0, 0));
  }
  EXPECT_NEAR(-c.forceOnTool().x(), 0.25 * 2.0, 1e-9);
  EXPECT_NEAR(p.x() - c.tip().x(), 0.25 * 2.0 / 1000.0, 1e-12);
  EXPECT_EQ(c.slipCount(), 1);
}

TEST(BoardContact, StickSlipAtLowSpeedSmoothSlidingAtHighSpeed) {
  // Slow: stick until mu_s F, jump back to mu_k F, stick again: one slip per
  // (mu_s - mu_k) F / k_t of travel. Fast: one slip, then smooth sliding.
  const force::BoardPlane plane{0.05, 0.0, 1.0};  // tilted along the motion: the slips show in F
  for (double speed : {0.002, 0.02}) {
    sim::BoardContact c(contactConfig(), plane);
    const double dt = 1.0 / 8000.0;
    Vec3 p(0.9, 0.0, plane.height(0.9, 0.0) - 5e-3);
    double f_min = 1e9, f_max = -1e9, drag_min = 1e9, drag_max = 0;
    const double travel = 0.02;
    const int n = static_cast<int>(travel / speed / dt);
    for (int i = 0; i < n; ++i) {
      p.x() += speed * dt;
      p.z() += plane.p1 * speed * dt;  // keep the depth along the board
      c.update(p, Vec3(speed, 0, 0));
      if (i > n / 4) {
        f_min = std::min(f_min, c.normalForce());
        f_max = std::max(f_max, c.normalForce());
        drag_min = std::min(drag_min, -c.forceOnTool().x());
        drag_max = std::max(drag_max, -c.forceOnTool().x());
      }
    }
    if (speed < 0.005) {
      const double per_slip = (0.4 - 0.25) * 2.0 / 1000.0;
      EXPECT_NEAR(static_cast<double>(c.slipCount()), travel / per_slip, 0.1 * travel / per_slip);
      EXPECT_NEAR(drag_max, 0.4 * f_max, 0.01);
      EXPECT_LT(drag_min, 0.26 * f_max);
      // Each slip moves the tip 0.3 mm down a 0.05 slope: a step of k_z 0.05 3e-4 = 6 mN in F.
      EXPECT_GT(f_max - f_min, 0.004);
    } else {
      EXPECT_EQ(c.slipCount(), 1);
      EXPECT_NEAR(drag_min, drag_max, 1e-6);
    }
  }
}

TEST(BoardContact, LiftOffReleasesTheTip) {
  const force::BoardPlane plane{0.0, 0.0, 1.0};
  sim::BoardContact c(contactConfig(), plane);
  c.update(Vec3(0.9, 0, 0.995), Vec3::Zero());
  c.update(Vec3(0.9005, 0, 0.995), Vec3::Zero());  // bent
  ASSERT_TRUE(c.inContact());
  c.update(Vec3(0.9005, 0, 1.001), Vec3::Zero());
  EXPECT_FALSE(c.inContact());
  EXPECT_EQ(c.forceOnTool().norm(), 0.0);
  EXPECT_LT((c.tip() - Vec3(0.9005, 0, 1.001)).norm(), 1e-15);
  c.setPlane(force::BoardPlane{0.0, 0.0, 1.01});  // a second board, higher
  c.update(Vec3(0.9005, 0, 1.001), Vec3::Zero());
  EXPECT_NEAR(c.normalForce(), 400.0 * 0.009, 1e-9);
}

TEST(ForceSensorModel, NoiseBiasAndDeterminism) {
  sim::ForceSensorConfig cfg;
  cfg.noise_n = 0.5;
  cfg.bias_n = Vec3(0.1, -0.2, -0.8);
  cfg.seed = 3;
  sim::ForceSensorModel a(cfg), b(cfg);
  const int n = 40000;
  Vec3 sum = Vec3::Zero(), sum_sq = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    a.advance(Vec3(0, 0, 2.0), 0.004);
    b.advance(Vec3(0, 0, 2.0), 0.004);
    const force::WrenchSample s = a.read(), t = b.read();
    EXPECT_EQ(s.force_b, t.force_b);
    sum += s.force_b;
    sum_sq += s.force_b.cwiseProduct(s.force_b);
  }
  const Vec3 mean = sum / n;
  const Vec3 sd = (sum_sq / n - mean.cwiseProduct(mean)).cwiseSqrt();
  EXPECT_LT((mean - Vec3(0.1, -0.2, 1.2)).norm(), 4 * 0.5 / std::sqrt(n) * std::sqrt(3.0));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd(i), 0.5, 0.5 * 0.02);
}

TEST(ForceSensorModel, FilterChannelsAreTheJr3Cascade) {
  // Channel n: n first-order stages at 500, 125, ... Hz (8 kHz / 16 / 4^(k-1)), unit DC gain.
  EXPECT_DOUBLE_EQ(force::jr3StageCutoffHz(1), 500.0);
  EXPECT_DOUBLE_EQ(force::jr3StageCutoffHz(2), 125.0);
  EXPECT_DOUBLE_EQ(force::jr3StageCutoffHz(3), 31.25);
  for (int channel = 0; channel <= 3; ++channel) {
    sim::ForceSensorConfig cfg;
    cfg.noise_n = 0.0;
    cfg.bias_n.setZero();
    cfg.filter_channel = channel;
    // A sine at the last stage's cutoff: amplitude ratio = prod_k 1 / sqrt(1 + (f / f_k)^2).
    const double f = channel == 0 ? 100.0 : force::jr3StageCutoffHz(channel);
    double expected = 1.0;
    for (int k = 1; k <= channel; ++k) expected /= std::hypot(1.0, f / force::jr3StageCutoffHz(k));
    sim::ForceSensorModel m(cfg);
    const double dt = 1.0 / 8000.0;
    double peak = 0.0;
    const int n = static_cast<int>(20.0 / f / dt);
    for (int i = 0; i < n; ++i) {
      m.advance(Vec3(0, 0, std::sin(2 * M_PI * f * i * dt)), dt);
      if (i > n / 2) peak = std::max(peak, m.filtered().z());
    }
    // The DSP's sampling adds a little phase but (at f << 8 kHz) almost no gain error.
    EXPECT_NEAR(peak, expected, 0.02 * expected) << "channel " << channel;
  }
}

TEST(ForceSensorModel, SaturatesAtFullScale) {
  sim::ForceSensorConfig cfg;
  cfg.noise_n = 0.0;
  cfg.bias_n.setZero();
  cfg.full_scale_n = 100.0;
  sim::ForceSensorModel m(cfg);
  m.advance(Vec3(0, 0, 99.0), 0.01);
  EXPECT_FALSE(m.read().saturated);
  m.advance(Vec3(0, 0, 150.0), 0.05);
  const force::WrenchSample s = m.read();
  EXPECT_TRUE(s.saturated);
  EXPECT_EQ(s.force_b.z(), 100.0);
}

}  // namespace
}  // namespace vgfc
