// The drawing controller in closed loop on the models (hal/sim/force_cell.hpp): k_z = 400 N/m,
// T_rob = 0.1 s, 0.5 N sensor noise, at 250 Hz and the thesis' 15 Hz. Contact from 5 cm, the
// stationary error, the vision feed-forward on a tilted line, the plane estimate on
// thesis-like data, a second board, contact loss, faults, the stiffness estimate, allocation.
// Prints the measured numbers as [force] lines (docs/results/force.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "force/gain_design.hpp"
#include "support/force_harness.hpp"

namespace vgfc::force {
namespace {

constexpr double kForceRef = 2.0;

bool inContact(const test::TickRecord& r) { return r.phase == ContactPhase::kContact; }

double gainFor(const ForceSettings& s) {
  ForceLoopModel m;
  m.period_s = s.period_s;
  m.jr3_filter = s.signal.jr3_filter;
  m.lowpass_hz = s.signal.lowpass_hz;
  return chooseGain(m, 0.5, 0.1);
}

// Dots seen by stereo with a height error of sigma_z: the prior of the board.
PlanePrior stereoPrior(const BoardPlane& board, const Vec3* dots, int n, double sigma_z, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> noise(0.0, sigma_z);
  Vec3 seen[8];
  for (int i = 0; i < n; ++i) {
    seen[i] = dots[i];
    seen[i].z() = board.height(dots[i]) + noise(gen);
  }
  PlanePrior prior;
  EXPECT_TRUE(planePriorFromPoints(seen, n, sigma_z, &prior));
  return prior;
}

Vec3 onBoard(const BoardPlane& b, double x, double y) { return Vec3(x, y, b.height(x, y)); }

sim::ForceCellConfig cellFor(const BoardPlane& board, unsigned seed, double stiffness_n_per_m = 400.0,
                             double robot_lag_s = 0.1) {
  sim::ForceCellConfig c;
  c.board = board;
  c.sensor.seed = seed;
  c.contact.stiffness_n_per_m = stiffness_n_per_m;
  c.robot_lag_s = robot_lag_s;
  return c;
}

test::IdealVisionConfig visionFor(unsigned seed) {
  test::IdealVisionConfig v;
  v.seed = 1000 + seed;
  return v;
}

// The pen 5 cm above the first dot along the normal, the prior from three dots (2 mm), approach.
struct Drawing {
  Drawing(double rate_hz, const BoardPlane& board_plane, unsigned seed, const Vec3* dot_list, int dot_count,
          ForceSettings s = ForceSettings{}, double stiffness_n_per_m = 400.0)
      : board(board_plane), settings(withRate(s, rate_hz)),
        loop(settings, cellFor(board_plane, seed, stiffness_n_per_m), visionFor(seed),
             dot_list[0] + 0.05 * board_plane.upNormal()),
        dots(dot_list), n(dot_count) {
    loop.controller.resetPlane(stereoPrior(board, dots, n, 0.002, seed));
    loop.vision.setTarget(dots[0]);
    loop.controller.startApproach();
  }
  // The rate, and K_F by the design rule for 0.5 N noise and a 0.1 N budget (gain_design.hpp):
  // 1 / (4 k_z T_rob) at 250 Hz, lower at 15 Hz.
  static ForceSettings withRate(ForceSettings s, double rate_hz) {
    s.period_s = 1.0 / rate_hz;
    s.gain_m_per_n_s = gainFor(s);
    return s;
  }
  // Contact, then (as the mission does) the pen held on the dot while the touch-down's
  // stiffness probe lasts.
  bool acquire(double max_s = 30.0) {
    const bool ok = loop.runUntil(inContact, max_s);
    contact_s = loop.time();
    while (ok && loop.controller.probing() && loop.time() < contact_s + 10.0) loop.tick();
    probed_s = loop.time();
    return ok;
  }
  // Draws to dot i for duration_s; returns the start time.
  double line(int i, double duration_s) {
    const double t0 = loop.time();
    loop.vision.setTarget(dots[i % n]);
    loop.run(duration_s);
    return t0;
  }
  BoardPlane board;
  ForceSettings settings;
  test::ForceLoop loop;
  const Vec3* dots;
  int n;
  double contact_s = 0.0;
  double probed_s = 0.0;
};

// Thesis-like board and dots: the plane of thesis 3.4, a 20 x 20 cm right triangle.
const BoardPlane kThesisBoard{-0.0478, 0.0155, 1.237};
const Vec3 kThesisDots[3] = {onBoard(kThesisBoard, 0.8, -0.1), onBoard(kThesisBoard, 1.0, -0.1),
                             onBoard(kThesisBoard, 1.0, 0.1)};

TEST(ForceLoop, ContactFromFiveCentimetresWithoutOvershoot) {
  for (double rate : {250.0, 15.0}) {
    double worst = 0.0, slowest = 0.0;
    for (unsigned seed = 1; seed <= 5; ++seed) {
      Drawing d(rate, kThesisBoard, seed, kThesisDots, 3);
      ASSERT_TRUE(d.acquire()) << rate << " seed " << seed;
      EXPECT_GT(d.loop.cell().trueForce(), 0.0);  // a real contact, not a false alarm
      d.loop.run(3.0);                            // hold on the dot
      // The touch-down and the stiffness probe (F_r -+ half) within 0.5 N of the probe's top,
      // then F_r within 0.5 N.
      const double probe_top = kForceRef * (1.0 + d.settings.stiffness_probe_fraction);
      EXPECT_LE(test::maxTrueForce(d.loop.records, 0.0, d.probed_s), probe_top + 0.5) << rate << " seed " << seed;
      const double peak = test::maxTrueForce(d.loop.records, d.probed_s);
      EXPECT_LE(peak, kForceRef + 0.5) << rate << " seed " << seed;
      EXPECT_EQ(d.loop.controller.contactLosses(), 0);
      worst = std::max(worst, peak);
      slowest = std::max(slowest, d.contact_s);
    }
    std::printf("[force] contact from 5 cm at %g Hz, seeds 1-5: peak true force %.3f N (limit %.1f), contact after at most %.2f s\n",
                rate, worst, kForceRef + 0.5, slowest);
  }
}

TEST(ForceLoop, ContactWithoutAPriorComesSlowlyAndSafely) {
  // Only a horizontal guess 2 cm off with 5 cm uncertainty: the whole approach is at contact speed.
  ForceSettings s;
  test::ForceLoop loop(s, cellFor(kThesisBoard, 9), visionFor(9), kThesisDots[0] + Vec3(0, 0, 0.05));
  loop.controller.resetPlane(planePrior(BoardPlane{0, 0, kThesisDots[0].z() + 0.02}, Vec2(0.9, 0.0), 0.1, 0.05));
  loop.vision.setTarget(kThesisDots[0]);
  loop.controller.startApproach();
  ASSERT_TRUE(loop.runUntil(inContact, 30.0));
  const double contact_s = loop.time();
  while (loop.controller.probing()) loop.tick();
  const double probed_s = loop.time();
  loop.run(3.0);
  const double peak = test::maxTrueForce(loop.records, probed_s);
  std::printf("[force] contact from 5 cm with no prior, 250 Hz: after %.2f s, peak true force %.3f N after the stiffness probe\n",
              contact_s, peak);
  EXPECT_LE(test::maxTrueForce(loop.records, 0.0, probed_s), kForceRef * (1.0 + s.stiffness_probe_fraction) + 0.5);
  EXPECT_LE(peak, kForceRef + 0.5);
}

TEST(ForceLoop, StationaryTrueForceErrorIsSmall) {
  for (double rate : {250.0, 15.0}) {
    double worst = 0.0, worst_bias = 0.0;
    for (unsigned seed = 1; seed <= 3; ++seed) {
      Drawing d(rate, kThesisBoard, seed, kThesisDots, 3);
      ASSERT_TRUE(d.acquire());
      d.loop.run(2.0);
      const double t0 = d.loop.time();
      d.loop.run(10.0);
      const double rms = test::forceRmsError(d.loop.records, kForceRef, t0, d.loop.time() + 1.0);
      EXPECT_LT(rms, 0.2) << rate << " seed " << seed;
      worst = std::max(worst, rms);
      double mean = 0.0;
      int n = 0;
      for (const test::TickRecord& r : d.loop.records) {
        if (r.t_s >= t0) mean += r.true_force_n - kForceRef, ++n;
      }
      worst_bias = std::max(worst_bias, std::abs(mean / n));
    }
    std::printf("[force] stationary true-force RMS error at %g Hz (K_F %.5f m/(N s)) over 10 s, seeds 1-3: at most %.3f N "
                "(limit 0.2), of which a mean offset (the tare) up to %.3f N\n",
                rate, gainFor(Drawing::withRate(ForceSettings{}, rate)), worst, worst_bias);
  }
}

TEST(ForceLoop, FeedForwardAtLeastHalvesTheErrorAlongATiltedLine) {
  // A 20 cm line up a board tilted 3 deg along the line, on the on-line estimate from the stereo prior.
  const double t = std::tan(3.0 * kRadPerDeg);
  const BoardPlane board{t, 0.0, 1.0 - 0.9 * t};
  const Vec3 dots[3] = {onBoard(board, 0.8, 0.0), onBoard(board, 1.0, 0.0), onBoard(board, 1.0, 0.15)};
  for (double rate : {250.0, 15.0}) {
    double with_ff = 0, without_ff = 0;
    for (unsigned seed = 1; seed <= 3; ++seed) {
      double rms[2];
      for (int ff = 0; ff < 2; ++ff) {
        ForceSettings s;
        s.vision_feed_forward = ff == 1;
        Drawing d(rate, board, seed, dots, 3, s);
        ASSERT_TRUE(d.acquire());
        d.loop.run(1.0);
        const double t0 = d.line(1, 8.0);
        rms[ff] = test::forceRmsError(d.loop.records, kForceRef, t0, d.loop.time() + 1.0);
      }
      std::printf("[force] 20 cm line, 3 deg, %g Hz, seed %u: true-force RMS error %.3f N with feed-forward, %.3f N without\n",
                  rate, seed, rms[1], rms[0]);
      EXPECT_LE(2.0 * rms[1], rms[0]) << rate << " seed " << seed;
      with_ff += rms[1] / 3;
      without_ff += rms[0] / 3;
    }
    std::printf("[force] 20 cm line, 3 deg, %g Hz, mean of seeds 1-3: %.3f N with feed-forward, %.3f N without (x%.1f)\n",
                rate, with_ff, without_ff, without_ff / with_ff);
  }
}

struct PlaneErrors {
  double along_deg;   // slope along the line
  double slope_deg;   // angle between the normals
  double height_mm;   // worst height error over the given points
};

PlaneErrors planeErrors(const BoardPlane& est, const BoardPlane& truth, const Vec3& a, const Vec3& b) {
  const Vec2 dir = (b - a).head<2>().normalized();
  PlaneErrors e;
  e.along_deg = std::abs(std::atan(est.p1 * dir.x() + est.p2 * dir.y()) - std::atan(truth.p1 * dir.x() + truth.p2 * dir.y())) / kRadPerDeg;
  e.slope_deg = slopeAngleBetween(est, truth) / kRadPerDeg;
  e.height_mm = 0.0;
  for (double f : {0.0, 0.5, 1.0}) {
    const Vec3 p = a + f * (b - a);
    e.height_mm = std::max(e.height_mm, 1e3 * std::abs(est.height(p) - truth.height(p)));
  }
  return e;
}

TEST(ForceLoop, PlaneEstimateConvergesOnThesisLikeData) {
  // Contact at dot 1, then three 7 s lines around the triangle, with stick-slip and noise.
  // A single line leaves the slope across it unobservable (it keeps the prior's error, as the
  // thesis' Figure 3.15 shows until the second line): at the end of line 1 the check is on what
  // line 1 can see, the slope along it and the height along it; from the end of line 2 on, on
  // the whole plane.
  for (double rate : {250.0, 15.0}) {
    PlaneErrors worst1{0, 0, 0}, worst3{0, 0, 0};
    double prior_worst = 0.0;
    long slips = 0;
    for (unsigned seed = 1; seed <= 5; ++seed) {
      Drawing d(rate, kThesisBoard, seed, kThesisDots, 3);
      prior_worst = std::max(prior_worst, slopeAngleBetween(d.loop.controller.plane(), kThesisBoard) / kRadPerDeg);
      ASSERT_TRUE(d.acquire());
      d.loop.run(0.5);
      d.line(1, 7.0);
      const PlaneErrors e1 = planeErrors(d.loop.controller.plane(), kThesisBoard, kThesisDots[0], kThesisDots[1]);
      d.line(2, 7.0);
      const double t3 = d.line(3, 7.0);
      PlaneErrors e3{0, 0, 0};
      for (const test::TickRecord& r : d.loop.records) {
        if (r.t_s < t3) continue;
        for (int i = 0; i < 3; ++i) {
          const PlaneErrors e = planeErrors(r.estimate, kThesisBoard, kThesisDots[i], kThesisDots[(i + 1) % 3]);
          e3.slope_deg = std::max(e3.slope_deg, e.slope_deg);
          e3.height_mm = std::max(e3.height_mm, e.height_mm);
        }
      }
      if (rate > 100) {
        EXPECT_LT(e1.along_deg, 0.05) << "seed " << seed;
        EXPECT_LT(e1.height_mm, 1.0) << "seed " << seed;
        EXPECT_LT(e3.slope_deg, 0.05) << "seed " << seed;
        EXPECT_LT(e3.height_mm, 1.0) << "seed " << seed;
      } else {
        EXPECT_LT(e3.slope_deg, 0.2) << "seed " << seed;  // the thesis' 15 Hz result: about 0.2 deg
      }
      worst1 = {std::max(worst1.along_deg, e1.along_deg), std::max(worst1.slope_deg, e1.slope_deg),
                std::max(worst1.height_mm, e1.height_mm)};
      worst3 = {0, std::max(worst3.slope_deg, e3.slope_deg), std::max(worst3.height_mm, e3.height_mm)};
      slips += d.loop.cell().contact().slipCount();
      EXPECT_EQ(d.loop.controller.planeEstimator().automaticResets(), 0) << "seed " << seed;  // no false alarm
      EXPECT_EQ(d.loop.controller.contactLosses(), 0) << "seed " << seed;
    }
    EXPECT_GT(slips, 0);
    std::printf("[force] plane on thesis-like data at %g Hz, seeds 1-5: prior slope error up to %.2f deg; end of line 1: "
                "along-line slope error %.3f deg, height error on the line %.3f mm (slope across still %.2f deg); through line 3: "
                "slope error %.3f deg, height error at the dots %.3f mm; %ld stick-slip events\n",
                rate, prior_worst, worst1.along_deg, worst1.height_mm, worst1.slope_deg, worst3.slope_deg, worst3.height_mm, slips);
  }
}

TEST(ForceLoop, SecondBoardAfterAReset) {
  // Draw on board 1, lift, reset the estimate with the prior of board 2's dots, draw there.
  Drawing d(250.0, kThesisBoard, 4, kThesisDots, 3);
  ASSERT_TRUE(d.acquire());
  d.loop.run(0.5);
  d.line(1, 7.0);
  d.loop.controller.stop();
  d.loop.moveSetpoint(d.loop.setpoint() + Vec3(0, 0, 0.05));
  d.loop.run(1.0);
  const BoardPlane second{0.035, -0.03, 1.12};  // 3 cm lower than board 1 at its first dot
  const Vec3 dots2[3] = {onBoard(second, 1.0, -0.1), onBoard(second, 0.8, -0.1), onBoard(second, 0.8, 0.1)};
  d.loop.cell().contact().setPlane(second);
  d.loop.moveSetpoint(dots2[0] + 0.05 * second.upNormal());
  d.loop.run(2.0);
  d.loop.controller.resetPlane(stereoPrior(second, dots2, 3, 0.002, 44));
  d.loop.vision.setTarget(dots2[0]);
  d.loop.controller.startApproach();
  ASSERT_TRUE(d.loop.runUntil(inContact, 30.0));
  const double t_contact = d.loop.time();
  d.loop.run(0.5);
  d.loop.vision.setTarget(dots2[1]);
  d.loop.run(7.0);
  const PlaneErrors e1 = planeErrors(d.loop.controller.plane(), second, dots2[0], dots2[1]);
  d.loop.vision.setTarget(dots2[2]);
  d.loop.run(7.0);
  const PlaneErrors e2 = planeErrors(d.loop.controller.plane(), second, dots2[1], dots2[2]);
  std::printf("[force] second board (%.1f deg, %.1f cm lower) after a reset: end of its line 1: along %.3f deg, height %.3f mm; "
              "end of line 2: slope %.3f deg, height %.3f mm; peak force %.3f N\n",
              second.tilt() / kRadPerDeg, 1e2 * (kThesisBoard.height(dots2[0]) - dots2[0].z()), e1.along_deg, e1.height_mm, e2.slope_deg, e2.height_mm,
              test::maxTrueForce(d.loop.records, t_contact - 1.0));
  EXPECT_LT(e1.along_deg, 0.05);
  EXPECT_LT(e1.height_mm, 1.0);
  EXPECT_LT(e2.slope_deg, 0.05);
  EXPECT_LT(e2.height_mm, 1.0);
  EXPECT_LE(test::maxTrueForce(d.loop.records, t_contact - 1.0), kForceRef + 0.5);
}

TEST(ForceLoop, SuddenChangeOfPlaneUnderThePenResetsItself) {
  // While drawing, the board is swapped for one 6 mm lower and tilted 2 deg more: contact is
  // lost, the pen returns, the contact rows disagree with the estimate until it resets its
  // covariance (PlaneEstimator::automaticResets) and follows the new board.
  Drawing d(250.0, kThesisBoard, 2, kThesisDots, 3);
  ASSERT_TRUE(d.acquire());
  d.loop.run(0.5);
  d.line(1, 7.0);
  d.line(2, 3.0);
  const BoardPlane moved{kThesisBoard.p1 + std::tan(2.0 * kRadPerDeg), kThesisBoard.p2, 0.0};
  BoardPlane second = moved;
  const Vec3 here = d.loop.cell().tip();
  second.p4 = here.z() - 0.006 - moved.p1 * here.x() - moved.p2 * here.y();
  d.loop.cell().contact().setPlane(second);
  const long resets = d.loop.controller.planeEstimator().automaticResets();
  const double t_swap = d.loop.time();
  d.loop.run(4.0);
  const Vec3 dots2[3] = {onBoard(second, 1.0, 0.1), onBoard(second, 0.8, -0.1), onBoard(second, 1.0, -0.1)};
  d.loop.vision.setTarget(dots2[1]);
  d.loop.run(7.0);
  d.loop.vision.setTarget(dots2[2]);
  d.loop.run(7.0);
  const PlaneErrors e = planeErrors(d.loop.controller.plane(), second, dots2[1], dots2[2]);
  std::printf("[force] sudden change of board under the pen (6 mm lower, +2 deg): %ld contact loss(es), %ld automatic reset(s); "
              "14 s later: slope error %.3f deg, height error %.3f mm; peak force after %.3f N\n",
              d.loop.controller.contactLosses(), d.loop.controller.planeEstimator().automaticResets() - resets, e.slope_deg,
              e.height_mm, test::maxTrueForce(d.loop.records, t_swap));
  EXPECT_GE(d.loop.controller.contactLosses(), 1);
  EXPECT_GE(d.loop.controller.planeEstimator().automaticResets(), resets + 1);
  EXPECT_LT(e.slope_deg, 0.05);
  EXPECT_LT(e.height_mm, 1.0);
  EXPECT_LE(test::maxTrueForce(d.loop.records, t_swap), kForceRef + 0.5);
}

TEST(ForceLoop, ContactLossReturnsByVisionWithoutASpike) {
  // The board drops 3 cm while the pen draws: the force only says "no contact"; the vision
  // says how far the board is, so the pen returns fast until the guard band, then touches at
  // contact speed. Compared with the same drop without vision (contact speed all the way).
  double times[2];
  for (int vision = 0; vision < 2; ++vision) {
    Drawing d(250.0, kThesisBoard, 3, kThesisDots, 3);
    ASSERT_TRUE(d.acquire());
    d.loop.run(1.0);
    d.loop.vision.setTarget(kThesisDots[1]);
    d.loop.run(2.0);
    BoardPlane lower = kThesisBoard;
    lower.p4 -= 0.03;
    d.loop.cell().contact().setPlane(lower);
    // The vision sees the dot on the lowered board; without vision the servo holds the pen.
    d.loop.vision.setTarget(onBoard(lower, 1.0, -0.1));
    const double t_drop = d.loop.time();
    const bool vision_on = vision == 1;
    ASSERT_TRUE(d.loop.runUntil([](const test::TickRecord& r) { return r.phase == ContactPhase::kLost; }, 2.0, vision_on));
    ASSERT_TRUE(d.loop.runUntil(inContact, 10.0, vision_on));
    times[vision] = d.loop.time() - t_drop;
    d.loop.run(2.0, vision_on);
    const double peak = test::maxTrueForce(d.loop.records, t_drop);
    EXPECT_LE(peak, kForceRef + 0.5) << vision;
    EXPECT_EQ(d.loop.controller.contactLosses(), 1);
  }
  std::printf("[force] board dropped 3 cm while drawing: back in contact after %.2f s with the vision return, %.2f s at contact speed\n",
              times[1], times[0]);
  EXPECT_LT(times[1], 0.75 * times[0]);
}

void injectNan(ForceInput& in) { in.wrench.force_b.z() = std::nan(""); }
void injectSaturation(ForceInput& in) { in.wrench.saturated = true; }
void injectSpike(ForceInput& in) { in.wrench.force_b.z() += 25.0; }
void injectBadPosition(ForceInput& in) { in.tool_b.x() = HUGE_VAL; }

TEST(ForceLoop, FaultsGiveAStatusNeverACommand) {
  struct Case {
    void (*inject)(ForceInput&);
    ForceStatus expected;
  };
  const Case cases[] = {{injectNan, ForceStatus::kNonFiniteWrench},
                        {injectSaturation, ForceStatus::kSensorSaturated},
                        {injectSpike, ForceStatus::kForceLimit},
                        {injectBadPosition, ForceStatus::kNonFiniteInput}};
  for (const Case& c : cases) {
    Drawing d(250.0, kThesisBoard, 1, kThesisDots, 3);
    ASSERT_TRUE(d.acquire());
    d.loop.vision.setTarget(kThesisDots[1]);
    d.loop.run(1.0);
    d.loop.setInjector(c.inject);
    const ForceCommand bad = d.loop.tick();
    EXPECT_EQ(bad.status, c.expected) << toString(c.expected);
    EXPECT_EQ(bad.phase, ContactPhase::kFault);
    EXPECT_FALSE(bad.ok());
    EXPECT_EQ(bad.velocity_b, Vec3::Zero());
    // Latched: good samples do not bring the command back.
    d.loop.setInjector(nullptr);
    for (int i = 0; i < 10; ++i) {
      const ForceCommand c2 = d.loop.tick();
      EXPECT_EQ(c2.status, c.expected);
      EXPECT_EQ(c2.velocity_b, Vec3::Zero());
    }
    d.loop.controller.clearFault();
    EXPECT_EQ(d.loop.controller.phase(), ContactPhase::kIdle);
    EXPECT_TRUE(d.loop.tick().ok());
  }
}

TEST(ForceLoop, StiffnessEstimateFixesTheOffsetOfAWrongNominal) {
  // The nominal k_z 25% low: without the estimate (2.50) puts the board F_r (1/300 - 1/400) =
  // 1.7 mm too high; with it (and the touch-down probe) the offset is right.
  double height[2], k_est = 0;
  for (int estimate = 0; estimate < 2; ++estimate) {
    ForceSettings s;
    s.stiffness_n_per_m = 300.0;
    s.estimate_stiffness = estimate == 1;
    Drawing d(250.0, kThesisBoard, 5, kThesisDots, 3, s);
    ASSERT_TRUE(d.acquire());
    d.loop.run(1.5);
    d.line(1, 7.0);
    height[estimate] = planeErrors(d.loop.controller.plane(), kThesisBoard, kThesisDots[0], kThesisDots[1]).height_mm;
    if (estimate == 1) k_est = d.loop.controller.stiffness();
  }
  std::printf("[force] nominal k_z 300 N/m for a 400 N/m contact: height error %.2f mm without the estimate, %.2f mm with it (k_z estimated %.0f N/m)\n",
              height[0], height[1], k_est);
  EXPECT_GT(height[0], 1.2);
  EXPECT_LT(height[1], 1.0);
  EXPECT_NEAR(k_est, 400.0, 40.0);
}

TEST(ForceLoop, StiffnessIsLearntDuringTheFirstLineAndTheGainFollows) {
  // The controller assumes 400 N/m; the contact is 100, 400 or 3000 N/m. As the mission does,
  // the pen stays on the first dot while the touch-down's probe lasts, then draws the first
  // line. Within 10 % of the truth by the line's end (and from then on), no overshoot beyond
  // 0.5 N of the probe's top or of F_r on the line, the gain K_F k_z T_rob the design's, and
  // the board's height on the line right.
  for (double k_true : {100.0, 400.0, 3000.0}) {
    double worst_err = 0.0, latest_s = 0.0, worst_peak = 0.0, worst_height = 0.0, worst_rms = 0.0;
    double worst_probe_peak = 0.0, longest_probe = 0.0, worst_raw = 0.0;
    for (unsigned seed = 1; seed <= 12; ++seed) {
      ForceSettings s;
      s.estimate_stiffness = true;
      Drawing d(250.0, kThesisBoard, seed, kThesisDots, 3, s, k_true);
      ASSERT_TRUE(d.acquire()) << k_true << " seed " << seed;
      // acquire() held the pen on the first dot while the touch-down's probe lasted.
      const double t0 = d.contact_s, t_line = d.probed_s;
      double within_s = -1.0;
      d.loop.vision.setTarget(kThesisDots[1]);
      while (d.loop.time() < t_line + 7.0) {
        d.loop.tick();
        const double err = std::abs(d.loop.controller.stiffness() - k_true) / k_true;
        if (err >= 0.1) within_s = -1.0;
        else if (within_s < 0.0) within_s = d.loop.time() - t0;
      }
      const double err = std::abs(d.loop.controller.stiffness() - k_true) / k_true;
      const double raw_err = std::abs(d.loop.controller.stiffnessEstimator().estimate() - k_true) / k_true;
      const double probe_peak = test::maxTrueForce(d.loop.records, 0.0, t_line) - kForceRef;
      const double peak = test::maxTrueForce(d.loop.records, t_line) - kForceRef;
      const double height = planeErrors(d.loop.controller.plane(), kThesisBoard, kThesisDots[0], kThesisDots[1]).height_mm;
      const double rms = test::forceRmsError(d.loop.records, kForceRef, t_line + 1.0, t_line + 7.0);
      EXPECT_TRUE(d.loop.controller.stiffnessEstimator().usable()) << k_true << " seed " << seed;
      EXPECT_LT(err, 0.1) << k_true << " seed " << seed;
      EXPECT_LT(raw_err, 0.1) << k_true << " seed " << seed;  // the range's clamp hides nothing
      EXPECT_GE(within_s, 0.0) << k_true << " seed " << seed;
      EXPECT_LT(probe_peak, 0.5 * kForceRef + 0.5) << k_true << " seed " << seed;  // the probe's top: F_r + 1 N
      EXPECT_LT(peak, 0.5) << k_true << " seed " << seed;
      EXPECT_LT(rms, 0.2) << k_true << " seed " << seed;
      EXPECT_LT(height, 1.0) << k_true << " seed " << seed;
      EXPECT_NEAR(d.loop.controller.gain() * d.loop.controller.gainStiffness(),
                  d.settings.gain_m_per_n_s * d.settings.stiffness_n_per_m, 1e-12);
      worst_err = std::max(worst_err, err);
      worst_raw = std::max(worst_raw, raw_err);
      latest_s = std::max(latest_s, within_s);
      worst_peak = std::max(worst_peak, peak);
      worst_probe_peak = std::max(worst_probe_peak, probe_peak);
      longest_probe = std::max(longest_probe, t_line - t0);
      worst_height = std::max(worst_height, height);
      worst_rms = std::max(worst_rms, rms);
    }
    std::printf("[force] k_z %.0f N/m (nominal 400), seeds 1-12: probe at the first dot at most %.2f s, peaking at "
                "F_r + %.2f N (its reference F_r + 1); after the 20 cm line the estimate within %.1f %% (unclamped %.1f %%; within 10 %% "
                "from at most %.2f s after the touch-down), on the line peak F_r + %.2f N, force RMS %.3f N, board "
                "height %.2f mm\n",
                k_true, longest_probe, worst_probe_peak, 100.0 * worst_err, 100.0 * worst_raw, latest_s, worst_peak, worst_rms, worst_height);
  }
}

TEST(ForceLoop, TheProbesRowsGiveTheHeightAtTheFirstDot) {
  // With the estimate on, the (2.50) rows of the probe wait for k_z and enter as their mean at
  // its end: on the first tick after it, the plane's height at the first dot is known to the
  // noise of a mean of the probe's rows (about 0.5 N / k_z / sqrt(n)), far inside the stereo
  // prior's 2 mm, and the error is within what the estimates say: the plane's sigma and the one
  // k_z's sigma gives every row alike, F_r sigma_k / k_z^2 (4 of their sigmas; over the seeds
  // the errors' RMS within twice theirs).
  double sum_z2 = 0.0, worst_sigma = 0.0, worst_err = 0.0;
  const unsigned seeds = 8;
  for (unsigned seed = 1; seed <= seeds; ++seed) {
    ForceSettings s;
    s.estimate_stiffness = true;
    Drawing d(250.0, kThesisBoard, seed, kThesisDots, 3, s);
    ASSERT_TRUE(d.acquire()) << seed;
    const long used = d.loop.controller.planeEstimator().usedRows();
    const double prior_sigma = d.loop.controller.planeEstimator().heightSigma(kThesisDots[0].x(), kThesisDots[0].y());
    d.loop.tick();
    const PlaneEstimator& pe = d.loop.controller.planeEstimator();
    EXPECT_GE(pe.usedRows(), used + 1) << seed;
    const double rows_sigma = pe.heightSigma(kThesisDots[0].x(), kThesisDots[0].y());
    const double k_sigma = kForceRef * d.loop.controller.stiffnessEstimator().relativeSigma() / d.loop.controller.stiffness();
    const double sigma = std::hypot(rows_sigma, k_sigma);
    const double err = d.loop.controller.plane().height(kThesisDots[0].x(), kThesisDots[0].y()) - kThesisDots[0].z();
    EXPECT_GT(prior_sigma, 0.001) << seed;  // nothing of the probe before its end
    EXPECT_LT(rows_sigma, 0.5 / 400.0 / std::sqrt(250.0)) << seed;  // a mean of at least 1 s of rows
    EXPECT_LT(std::abs(err), 4.0 * sigma) << seed;
    sum_z2 += (err / sigma) * (err / sigma);
    worst_sigma = std::max(worst_sigma, rows_sigma);
    worst_err = std::max(worst_err, std::abs(err));
  }
  const double rms_z = std::sqrt(sum_z2 / seeds);
  std::printf("[force] the probe's rows at the first dot, seeds 1-8: height error at most %.3f mm, the rows' sigma at "
              "most %.3f mm (k_z's adds its own), the errors' RMS %.2f sigma\n",
              1e3 * worst_err, 1e3 * worst_sigma, rms_z);
  EXPECT_LT(rms_z, 2.0);
}

TEST(ForceLoop, NoAllocationInAForceStep) {
  // Every phase: tare, approach, contact, drawing, loss and return; only the step is probed.
  const BoardPlane board = kThesisBoard;
  ForceSettings s;
  s.estimate_stiffness = true;
  ForceController controller(s);
  sim::ForceCell cell(cellFor(board, 1), kThesisDots[0] + 0.03 * board.upNormal());
  test::IdealVision vision(visionFor(1), s.period_s);
  controller.resetPlane(planePrior(board, Vec2(0.9, 0.0), 0.01, 0.003));
  controller.startApproach();
  Vec3 setpoint = cell.toolPosition();
  std::uint64_t allocations = 0;
  bool seen[6] = {};
  for (int k = 0; k < 250 * 20; ++k) {
    if (k == 250 * 8) vision.setTarget(kThesisDots[1]);
    if (k == 250 * 14) cell.contact().setPlane(BoardPlane{board.p1, board.p2, board.p4 - 0.01});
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
    seen[static_cast<int>(c.phase)] = true;
    if (c.ok()) setpoint += s.period_s * c.velocity_b;
    cell.step(setpoint, s.period_s);
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(seen[static_cast<int>(ContactPhase::kTare)]);
  EXPECT_TRUE(seen[static_cast<int>(ContactPhase::kApproach)]);
  EXPECT_TRUE(seen[static_cast<int>(ContactPhase::kContact)]);
  EXPECT_TRUE(seen[static_cast<int>(ContactPhase::kLost)]);
}

}  // namespace
}  // namespace vgfc::force
