// The draw mission on the thesis cell at three loop rates, seeds 1-3 (docs/results.md, "The loop
// at 1 kHz"): 1 kHz (tests/scenes/thesis_1khz.json), the default 250 Hz and the thesis' 15 Hz.
// At 1 kHz every run completes within the default cell's bounds with no deadline missed and no
// allocation after the seal; the loop's budget check on the simulated clock (ticks whose own CPU
// time exceeds the 1 ms period, loop.budget_misses) is printed; summary.json's controller record
// names the rates. The force's RMS
// error and overshoot at each rate, over the draw phase and from 1 s into it (after the
// touch-down's rise), are printed side by side for the results' table.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "support/mission_run.hpp"

using namespace vgfc::test;

namespace {
// The true force when the draw phase began.
double forceAtDrawStart(const MissionRun& r, const std::map<std::string, std::vector<double>>& tf) {
  const double t = num(r.summary, "mission_draw.phases.draw.start_s");
  const std::vector<double>& ts = tf.at("t_s");
  std::size_t j = 0;
  while (j + 1 < ts.size() && ts[j] < t) ++j;
  return tf.at("true_force_n")[j];
}
}  // namespace

TEST(DrawMission, OneKilohertzAgainst250And15Hz) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  const char* scenes[] = {"tests/scenes/thesis_1khz.json", "tests/scenes/thesis.json", "tests/scenes/thesis_15hz.json"};
  const double rates[] = {1000.0, 250.0, 15.0};
  std::vector<MissionRun> runs;
  for (const char* s : scenes)
    for (std::uint64_t seed = 1; seed <= 3; ++seed) runs.emplace_back(s, seed);
  runAll(&runs, 2, 240.0);
  printWorst("1khz", runs, 0, 3);
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t i = 3 * k; i < 3 * k + 3; ++i) {
      const MissionRun& r = runs[i];
      ASSERT_EQ(r.exit_code, 0) << r.scene << " seed " << r.seed << "\n" << r.log;
      // The true force from 1 s into the draw phase on: the drawing without its start.
      const auto tf = readCsv(r.dir + "/true_force.csv");
      const double t0 = num(r.summary, "mission_draw.phases.draw.start_s") + 1.0;
      const double t1 = num(r.summary, "mission_draw.phases.draw.end_s");
      const double f_ref = num(r.summary, "draw.force_ref_n");
      double sq = 0.0, peak = -1e9;
      std::size_t n = 0;
      for (std::size_t j = 0; j < tf.at("t_s").size(); ++j) {
        const double t = tf.at("t_s")[j], f = tf.at("true_force_n")[j];
        if (t < t0 || t > t1) continue;
        sq += (f - f_ref) * (f - f_ref);
        peak = std::max(peak, f - f_ref);
        ++n;
      }
      ASSERT_GT(n, 1000u);
      std::printf("[rate] %4.0f Hz seed %llu: force RMS %.3f N, overshoot %.3f N; from 1 s into the draw: RMS %.3f N, "
                  "overshoot %.3f N; %.3f N at the draw's start; ticks %.0f, deadline misses %.0f, budget misses %.0f, "
                  "tick CPU max %.0f us\n",
                  rates[k], static_cast<unsigned long long>(r.seed), num(r.summary, "draw.force_rms_err_n"),
                  num(r.summary, "draw.force_max_overshoot_n"), std::sqrt(sq / static_cast<double>(n)), peak,
                  forceAtDrawStart(r, tf), num(r.summary, "loop.ticks"), num(r.summary, "loop.deadline_misses"),
                  num(r.summary, "loop.budget_misses"), num(r.summary, "loop.tick_cpu_max_us"));
      EXPECT_NEAR(num(r.summary, "controller.rate_hz"), rates[k], 1e-6 * rates[k]);
      EXPECT_NEAR(num(r.summary, "controller.servo_rate_hz"), rates[k], 1e-6 * rates[k]);
      EXPECT_NEAR(num(r.summary, "controller.vision_rate_hz"), 30.0, 1e-9);
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const MissionRun& r = runs[i];
    printRun("1khz", r);
    expectCompleted(r, Bounds{}, "1khz");
    EXPECT_EQ(num(r.summary, "loop.deadline_misses"), 0.0);
    // The budget check (CPU time over the period) is printed above, not asserted: on a loaded
    // host the kernel's work for the thread (page reclaim) adds ticks of 1.5-2.6 ms at random,
    // which a rerun of the same seed does not repeat.
    // One tick per millisecond of the run.
    EXPECT_NEAR(num(r.summary, "loop.ticks"), 1000.0 * num(r.summary, "sim_time_s"), 2.0);
  }
}
