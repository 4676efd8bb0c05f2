// The draw mission on a cell that is not the controller's model (docs/results.md, The
// experiment): a contact of 150 and of 1200 N/m (the controller assumes 400; it estimates k_z at
// the first touch-down, docs/force-control.md) and a robot lag of 0.16 s (it assumes 0.1; it
// identifies T_rob from the park move). Every run completes within the default cell's bounds;
// the summary's mission_draw.stiffness_n_per_m is within 10 % of the scene's k_z and
// mission_draw.robot_lag_s within 20 % of its T_rob.
#include "support/mission_run.hpp"

using namespace vgfc::test;

TEST(DrawMission, UnknownStiffnessAndLag) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  struct Case {
    const char* scene;
    double stiffness_n_per_m, lag_s;
  };
  const Case cases[] = {{"tests/scenes/stiffness_150.json", 150.0, 0.1},
                        {"tests/scenes/stiffness_1200.json", 1200.0, 0.1},
                        {"tests/scenes/lag_0.16.json", 400.0, 0.16}};
  std::vector<MissionRun> runs;
  std::vector<const Case*> of;
  for (const Case& c : cases)
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      runs.emplace_back(c.scene, seed);
      of.push_back(&c);
    }
  runAll(&runs);
  printWorst("stiffness_150", runs, 0, 2);
  printWorst("stiffness_1200", runs, 2, 4);
  printWorst("lag_0.16", runs, 4, 6);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const MissionRun& r = runs[i];
    printRun(of[i]->scene, r);
    expectCompleted(r, Bounds{}, of[i]->scene);
    const double k = num(r.summary, "mission_draw.stiffness_n_per_m");
    const double lag = num(r.summary, "mission_draw.robot_lag_s");
    std::printf("[mission] %s seed %llu: k_z estimated %.0f N/m (true %.0f), T_rob identified %.4f s (true %.2f)\n",
                of[i]->scene, static_cast<unsigned long long>(r.seed), k, of[i]->stiffness_n_per_m, lag, of[i]->lag_s);
    EXPECT_NEAR(k, of[i]->stiffness_n_per_m, 0.1 * of[i]->stiffness_n_per_m) << of[i]->scene << " seed " << r.seed;
    // The (2.50) rows' height noise is the force's over k_z: a soft contact's slope is as good
    // as the estimator says (4 of its sigmas at the end), which at 150 N/m is most of the bound.
    const nlohmann::json* samples = at(r.summary, "mission_draw.plane_samples");
    ASSERT_TRUE(samples != nullptr && samples->is_array() && !samples->empty());
    const double sigma_deg = samples->back().at(4).get<double>();  // slope_sigma_deg at the end
    std::printf("[mission] %s seed %llu: plane slope error %.3f deg, the estimate's sigma %.3f deg\n", of[i]->scene,
                static_cast<unsigned long long>(r.seed), num(r.summary, "plane.slope_err_deg"), sigma_deg);
    EXPECT_LT(num(r.summary, "plane.slope_err_deg"), 4.0 * sigma_deg) << of[i]->scene << " seed " << r.seed;
    EXPECT_NEAR(lag, of[i]->lag_s, 0.2 * of[i]->lag_s) << of[i]->scene << " seed " << r.seed;
    EXPECT_EQ(r.summary["mission_draw"]["robot_lag_identified"], true);
    EXPECT_EQ(r.summary["mission_draw"]["stiffness_estimated"], true);
  }
}
