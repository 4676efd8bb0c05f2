// The draw mission on the thesis cell at three loop rates, seeds 1-3 (docs/results.md, "The loop
// at 1 kHz"): 1 kHz (tests/scenes/thesis_1khz.json), the default 250 Hz and the thesis' 15 Hz.
// At 1 kHz every run completes within the default cell's bounds with no deadline missed: on the
// simulated clock a miss is a tick whose own CPU time exceeds the 1 ms period (the loop's budget
// check, loop.budget_misses), and no allocation after the seal; summary.json's controller record
// names the rates. The force's RMS error and overshoot at each rate are printed side by side for
// the results' table.
#include <cstdio>

#include "support/mission_run.hpp"

using namespace vgfc::test;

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
      std::printf("[rate] %4.0f Hz seed %llu: force RMS %.3f N, overshoot %.3f N, ticks %.0f, deadline misses %.0f, "
                  "tick CPU max %.0f us\n",
                  rates[k], static_cast<unsigned long long>(r.seed), num(r.summary, "draw.force_rms_err_n"),
                  num(r.summary, "draw.force_max_overshoot_n"), num(r.summary, "loop.ticks"),
                  num(r.summary, "loop.deadline_misses"), num(r.summary, "loop.tick_cpu_max_us"));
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
    EXPECT_EQ(num(r.summary, "loop.budget_misses"), 0.0);
    EXPECT_LT(num(r.summary, "loop.tick_cpu_max_us"), 1000.0);
    // One tick per millisecond of the run.
    EXPECT_NEAR(num(r.summary, "loop.ticks"), 1000.0 * num(r.summary, "sim_time_s"), 2.0);
  }
}
