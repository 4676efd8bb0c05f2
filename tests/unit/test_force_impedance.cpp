// The target impedance of force/impedance.hpp: the 3 x 3 exponential against closed forms, the
// zero-order-hold discretisation against the analytic step response of the continuous
// second-order system (under-, critically and over-damped, and without a spring) at 1 kHz,
// 250 Hz and 15 Hz, the design's closed loop with the contact, the steady state F -> F_r on a
// spring contact, and the controller's impedance mode in closed loop on the models
// (hal/sim/force_cell.hpp). Prints [impedance] lines (docs/force-control.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "base/heap.hpp"
#include "force/impedance.hpp"
#include "math/rotation.hpp"
#include "support/force_harness.hpp"

namespace vgfc::force {
namespace {

constexpr double kForceRef = 2.0;

TEST(Impedance, ExponentialMatchesClosedForms) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 50; ++i) {
    // A rotation generator: Rodrigues' formula.
    const Vec3 w(u(gen), u(gen), u(gen));
    EXPECT_LT((matrixExponential3(skew(w)) - rotationFromAngleAxis(w)).cwiseAbs().maxCoeff(), 1e-12);
    // A Jordan block and a diagonal entry: e^a [1 t; 0 1] and e^b.
    const double a = u(gen), b = u(gen), t = u(gen);
    Mat3 m = Mat3::Zero();
    m(0, 0) = m(1, 1) = a;
    m(0, 1) = t;
    m(2, 2) = b;
    Mat3 e = Mat3::Zero();
    e(0, 0) = e(1, 1) = std::exp(a);
    e(0, 1) = t * std::exp(a);
    e(2, 2) = std::exp(b);
    EXPECT_LT((matrixExponential3(m) - e).cwiseAbs().maxCoeff(), 1e-12 * e.cwiseAbs().maxCoeff());
  }
}

// z(t) of M z'' + D z' + K z = u from rest, u constant: the textbook solutions.
double stepResponse(const ImpedanceDesign& d, double u, double t) {
  const double m = d.mass_kg, c = d.damping_n_s_per_m, k = d.stiffness_n_per_m;
  if (k == 0.0) {
    const double tau = m / c;
    return u / c * (t - tau * (1.0 - std::exp(-t / tau)));
  }
  const double w = std::sqrt(k / m), zeta = c / (2.0 * std::sqrt(k * m));
  if (std::abs(zeta - 1.0) < 1e-12) return u / k * (1.0 - std::exp(-w * t) * (1.0 + w * t));
  if (zeta < 1.0) {
    const double wd = w * std::sqrt(1.0 - zeta * zeta);
    return u / k * (1.0 - std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta * w / wd * std::sin(wd * t)));
  }
  const double s = std::sqrt(zeta * zeta - 1.0);
  const double r1 = -w * (zeta - s), r2 = -w * (zeta + s);
  return u / k * (1.0 + (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r1 - r2));
}

TEST(Impedance, ZeroOrderHoldIsExactForAHeldStep) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> k_of(100.0, 3000.0), w_of(1.0, 20.0), u_of(-3.0, 3.0);
  double worst = 0.0;
  for (double rate : {1000.0, 250.0, 15.0}) {
    const double h = 1.0 / rate;
    for (double zeta : {0.3, 0.7, 1.0, 2.5}) {
      for (double ratio : {0.0, 0.5, 1.0}) {
        const ImpedanceDesign d = designImpedance(k_of(gen), w_of(gen), zeta, ratio);
        ASSERT_TRUE(d.valid());
        const double u = u_of(gen);
        ImpedanceFilter f;
        f.setDesign(d, h);
        f.reset(0.0, 0.0);
        const int n = static_cast<int>(std::ceil(5.0 * rate / w_of(gen)));  // a few time constants
        double scale = 1e-12;
        for (int i = 1; i <= n; ++i) {
          f.step(u);
          const double z = stepResponse(d, u, i * h);
          scale = std::max(scale, std::abs(z));
          worst = std::max(worst, std::abs(f.z() - z) / scale);
          ASSERT_NEAR(f.z(), z, 1e-9 * scale) << rate << " Hz zeta " << zeta << " ratio " << ratio << " tick " << i;
          ASSERT_NEAR(f.rate(), (z - stepResponse(d, u, (i - 1) * h)) / h, 1e-9 * scale / h + 1e-15);
        }
      }
    }
  }
  std::printf("[impedance] ZOH step response against the analytic one (1 kHz, 250 Hz, 15 Hz; zeta 0.3-2.5; K 0-k): "
              "worst relative error %.1e\n",
              worst);
}

TEST(Impedance, DesignClosesTheLoopWithTheContactAtTheStatedPoles) {
  for (double k : {100.0, 400.0, 3000.0}) {
    for (double zeta : {0.7, 1.0}) {
      const double wn = 4.0;
      const ImpedanceDesign d = designImpedance(k, wn, zeta, 1.0);
      EXPECT_DOUBLE_EQ(d.stiffness_n_per_m, k);
      // M s^2 + D s + (K + k): its natural frequency and damping ratio.
      EXPECT_NEAR(std::sqrt((d.stiffness_n_per_m + k) / d.mass_kg), wn, 1e-12);
      EXPECT_NEAR(d.damping_n_s_per_m / (2.0 * std::sqrt(d.mass_kg * (d.stiffness_n_per_m + k))), zeta, 1e-12);
    }
  }
}

// The admittance driving the set-point of an ideal position-controlled arm on a spring: the
// reference path F_r / k below the surface; the sampled force held over each tick.
TEST(Impedance, SteadyStateOnASpringIsTheReferenceForce) {
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> k_of(100.0, 3000.0), f_of(0.5, 5.0), z0_of(-0.01, 0.01);
  for (int trial = 0; trial < 20; ++trial) {
    const double k = k_of(gen), f_ref = f_of(gen), h = trial % 2 ? 1.0 / 15.0 : 1.0 / 250.0;
    const double surface = 0.3, reference = surface - f_ref / k;
    ImpedanceFilter f;
    f.setDesign(designImpedance(k, 4.0, 1.0, trial % 3 == 0 ? 0.0 : 1.0), h);
    f.reset(z0_of(gen), 0.0);
    double force = 0.0;
    for (int i = 0; i < static_cast<int>(20.0 / h); ++i) {
      const double x = reference + f.z();
      force = std::max(0.0, k * (surface - x));
      f.step(force - f_ref);
    }
    EXPECT_NEAR(force, f_ref, 1e-6 * f_ref) << "k " << k << " F_r " << f_ref;
    EXPECT_NEAR(f.z(), 0.0, 1e-6 * f_ref / k);
  }
}

// ---- the controller's impedance mode in closed loop on the models --------------------------

const BoardPlane kThesisBoard{-0.0478, 0.0155, 1.237};
Vec3 onBoard(const BoardPlane& b, double x, double y) { return Vec3(x, y, b.height(x, y)); }
const Vec3 kDots[3] = {onBoard(kThesisBoard, 0.8, -0.1), onBoard(kThesisBoard, 1.0, -0.1),
                       onBoard(kThesisBoard, 1.0, 0.1)};

struct LineRun {
  double peak_n = 0.0, mean_err_n = 0.0, rms_n = 0.0;
  long losses = 0;
};

// Contact from 5 cm above the first dot (a prior 1 mm off in height), the probe when the
// stiffness is estimated, 2 s on the dot, then a line to the second dot and back.
LineRun drawLines(ForceMode mode, double rate_hz, unsigned seed, double world_k, bool estimate) {
  ForceSettings s;
  s.mode = mode;
  s.period_s = 1.0 / rate_hz;
  s.estimate_stiffness = estimate;
  sim::ForceCellConfig cell;
  cell.board = kThesisBoard;
  cell.sensor.seed = seed;
  cell.contact.stiffness_n_per_m = world_k;
  test::IdealVisionConfig vision;
  vision.seed = 1000 + seed;
  test::ForceLoop loop(s, cell, vision, kDots[0] + 0.05 * kThesisBoard.upNormal());
  loop.controller.resetPlane(planePrior(BoardPlane{kThesisBoard.p1, kThesisBoard.p2, kThesisBoard.p4 + 0.001},
                                        Vec2(0.9, 0.0), 0.01, 0.002));
  loop.vision.setTarget(kDots[0]);
  loop.controller.startApproach();
  EXPECT_TRUE(loop.runUntil([](const test::TickRecord& r) { return r.phase == ContactPhase::kContact; }, 30.0));
  while (loop.controller.probing() && loop.time() < 60.0) loop.tick();
  const double t_probed = loop.time();
  loop.run(2.0);
  loop.vision.setTarget(kDots[1]);
  loop.run(8.0);
  loop.vision.setTarget(kDots[0]);
  loop.run(8.0);
  LineRun r;
  r.peak_n = test::maxTrueForce(loop.records, t_probed);
  const double t0 = t_probed + 2.0;
  r.rms_n = test::forceRmsError(loop.records, kForceRef, t0, loop.time() + 1.0);
  int n = 0;
  for (const test::TickRecord& x : loop.records)
    if (x.t_s >= t0) r.mean_err_n += x.true_force_n - kForceRef, ++n;
  r.mean_err_n /= n;
  r.losses = loop.controller.contactLosses();
  return r;
}

TEST(Impedance, ControllerHoldsTheReferenceForceOnTheModels) {
  // The world's k_z from 150 to 1200 N/m against the nominal 400 with the on-line estimate (the
  // draw mission's setting), and the nominal world without it; 250 Hz and 15 Hz. The direct
  // law (2.47) on the same runs, for the comparison (docs/force-control.md).
  struct Case {
    double rate_hz, world_k;
    bool estimate;
  };
  const Case cases[] = {{250, 400, false}, {250, 400, true}, {250, 150, true}, {250, 1200, true}, {15, 400, true}};
  for (const Case& c : cases) {
    for (ForceMode mode : {ForceMode::kImpedance, ForceMode::kDirect}) {
      LineRun worst;
      for (unsigned seed = 1; seed <= 3; ++seed) {
        const LineRun r = drawLines(mode, c.rate_hz, seed, c.world_k, c.estimate);
        const std::string what = std::string(toString(mode)) + " " + std::to_string(c.rate_hz) + " Hz k " +
                                 std::to_string(c.world_k) + " seed " + std::to_string(seed);
        EXPECT_LE(r.peak_n, kForceRef + 0.5) << what;
        EXPECT_LT(r.rms_n, 0.3) << what;
        // (The soft contact's probe, F_r down to 1 N with the nominal's gain, may lose the pen
        // briefly in either mode: counted, not bounded.)
        if (c.world_k >= 400) {
          EXPECT_EQ(r.losses, 0) << what;
        }
        worst.losses += r.losses;
        worst.peak_n = std::max(worst.peak_n, r.peak_n);
        worst.rms_n = std::max(worst.rms_n, r.rms_n);
        if (std::abs(r.mean_err_n) > std::abs(worst.mean_err_n)) worst.mean_err_n = r.mean_err_n;
      }
      std::printf("[impedance] %-9s %g Hz, world k_z %g N/m, estimate %s, seeds 1-3: peak %.3f N, mean error %+.3f N, "
                  "RMS %.3f N over two 8 s lines, %ld contact losses\n",
                  toString(mode), c.rate_hz, c.world_k, c.estimate ? "on" : "off", worst.peak_n, worst.mean_err_n,
                  worst.rms_n, worst.losses);
    }
  }
}

TEST(Impedance, NoAllocationInAnImpedanceStep) {
  ForceSettings s;
  s.mode = ForceMode::kImpedance;
  s.estimate_stiffness = true;
  ForceController controller(s);
  sim::ForceCellConfig cfg;
  cfg.board = kThesisBoard;
  sim::ForceCell cell(cfg, kDots[0] + 0.03 * kThesisBoard.upNormal());
  test::IdealVision vision(test::IdealVisionConfig{}, s.period_s);
  controller.resetPlane(planePrior(kThesisBoard, Vec2(0.9, 0.0), 0.01, 0.003));
  controller.startApproach();
  vision.setTarget(kDots[0]);
  Vec3 setpoint = cell.toolPosition();
  std::uint64_t allocations = 0;
  bool contact = false;
  for (int k = 0; k < 250 * 15; ++k) {
    if (k == 250 * 10) vision.setTarget(kDots[1]);
    ForceInput in;
    in.wrench = cell.readSensor();
    in.tool_b = cell.toolPosition();
    vision.observe(cell.tip());
    in.vision_valid = true;
    in.vision_xy_dot = vision.xyDot();
    in.vision_offset_b = vision.offset();
    heap::Probe probe;
    const ForceCommand c = controller.step(in);
    allocations += probe.count();
    contact = contact || c.phase == ContactPhase::kContact;
    if (c.ok()) setpoint += s.period_s * c.velocity_b;
    cell.step(setpoint, s.period_s);
  }
  EXPECT_TRUE(contact);
  EXPECT_EQ(allocations, 0u);
}

TEST(Impedance, SettingsAreChecked) {
  ForceSettings s;
  s.mode = ForceMode::kImpedance;
  const char* bad = nullptr;
  EXPECT_TRUE(checkForceSettings(s, &bad));
  s.impedance.damping_ratio = 0.0;
  EXPECT_FALSE(checkForceSettings(s, &bad));
  EXPECT_STREQ(bad, "impedance.damping_ratio > 0");
  ForceMode m;
  EXPECT_TRUE(fromString("impedance", &m));
  EXPECT_EQ(m, ForceMode::kImpedance);
}

}  // namespace
}  // namespace vgfc::force
