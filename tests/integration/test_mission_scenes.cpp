// The draw mission on the thesis' single 15 Hz loop and on a board tilted 8 deg, seeds 1-5
// (docs/results.md, The experiment): both complete. The tilted board meets the default cell's
// bounds; the 15 Hz loop at least matches the thesis on the numbers it gives for the grasp
// (3 / 1 / 2 mm and 5 deg) and the force overshoot (0.6 N), and meets the other bounds of the
// default cell, except the plane's slope: at 15 Hz the (2.50) rows are 1/17 of 250 Hz's, each
// with the same 0.5 N of force noise, and the estimator itself reports a slope sigma of about
// 0.11 deg at the drawing's end (docs/results.md), so the thesis' "about 0.2" (one run) is
// under 2 of its sigmas: the bound is twice it, the rule of the noisy cell. On both scenes each
// run's slope error is within 4 of the sigmas its estimator reports at the end (the estimate
// is as good as it says).
#include "support/mission_run.hpp"

using namespace vgfc::test;

TEST(DrawMission, FifteenHertzAndTiltedBoard) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  std::vector<MissionRun> runs;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) runs.emplace_back("tests/scenes/thesis_15hz.json", seed);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) runs.emplace_back("tests/scenes/tilted_8deg.json", seed);
  runAll(&runs);
  printWorst("15hz", runs, 0, 5);
  printWorst("tilted_8deg", runs, 5, 10);
  Bounds thesis;  // the thesis' numbers where it gives them, else the default cell's
  thesis.grasp_mm = 3.0;
  thesis.grasp_deg = 5.0;
  thesis.overshoot_n = 0.6;
  thesis.slope_deg = 2 * 0.2;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const bool slow = i < 5;
    printRun(slow ? "15hz" : "tilted_8deg", runs[i]);
    expectCompleted(runs[i], slow ? thesis : Bounds{}, slow ? "15hz" : "tilted_8deg");
    if (slow) {
      EXPECT_NEAR(num(runs[i].summary, "loop.rate_hz"), 15.0, 1e-6);
    }
    const nlohmann::json* samples = at(runs[i].summary, "mission_draw.plane_samples");
    ASSERT_TRUE(samples != nullptr && samples->is_array() && !samples->empty());
    const double sigma_deg = samples->back().at(4).get<double>();  // slope_sigma_deg at the end
    std::printf("[mission] %s seed %llu: plane slope error %.3f deg, the estimate's sigma %.3f deg\n",
                slow ? "15hz" : "tilted_8deg", static_cast<unsigned long long>(runs[i].seed),
                num(runs[i].summary, "plane.slope_err_deg"), sigma_deg);
    EXPECT_LT(num(runs[i].summary, "plane.slope_err_deg"), 4.0 * sigma_deg) << runs[i].seed;
  }
}
