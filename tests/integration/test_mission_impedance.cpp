// The draw mission with the impedance law in contact (controller.force_mode "impedance",
// docs/force-control.md) on the thesis cell, seeds 1-5: every run completes within the default
// cell's bounds (docs/results.md, The experiment), and summary.json says which law ran.
#include "support/mission_run.hpp"

using namespace vgfc::test;

TEST(DrawMission, ImpedanceModeOnTheThesisCellOnSeedsOneToFive) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  std::vector<MissionRun> runs;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) runs.emplace_back("tests/scenes/thesis_impedance.json", seed);
  runAll(&runs);
  printWorst("thesis_impedance", runs, 0, 5);
  for (const MissionRun& r : runs) {
    printRun("thesis_impedance", r);
    expectCompleted(r, Bounds{}, "thesis_impedance");
    const nlohmann::json* mode = at(r.summary, "controller.force_mode");
    ASSERT_TRUE(mode != nullptr && mode->is_string()) << r.log;
    EXPECT_EQ(mode->get<std::string>(), "impedance");
  }
}

// The same scene with the parameter overriding the scene's law: the direct law runs.
TEST(DrawMission, ForceModeParameterOverridesTheScene) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  std::vector<MissionRun> runs = {{"tests/scenes/thesis_impedance.json", 1, {"--param", "FORCE_MODE=0"}}};
  runAll(&runs);
  ASSERT_EQ(runs[0].exit_code, 0) << runs[0].log;
  const nlohmann::json* mode = at(runs[0].summary, "controller.force_mode");
  ASSERT_TRUE(mode != nullptr && mode->is_string());
  EXPECT_EQ(mode->get<std::string>(), "direct");
}
