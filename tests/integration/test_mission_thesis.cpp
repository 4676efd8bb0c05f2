// The thesis experiment on the default cell (issue 9, "done when"), seeds 1-5: build/sim/vgfc
// runs the draw mission with the calibration of the calibrate mission; every run completes,
// and the simulator's truth holds the grasp within 2 mm per axis and 2 deg, the true contact
// force within 0.3 N RMS and 0.5 N of overshoot at F_r = 2 N with 0.5 N sensor noise and no
// loss of contact, the ink within 1 mm RMS and 3 mm worst of the segments between the dots,
// every dot within 2 mm, the plane's slope within 0.1 deg and its offset within 2 mm; no
// deadline missed, no allocation after the seal. `make test` builds the firmware first.
#include "integration/test_mission_support.hpp"

using namespace vgfc::test;

TEST(DrawMission, ThesisCellOnSeedsOneToFive) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  std::vector<MissionRun> runs;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) runs.emplace_back("tests/scenes/thesis.json", seed);
  runAll(&runs);
  printWorst("thesis", runs, 0, 5);
  for (const MissionRun& r : runs) {
    printRun("thesis", r);
    expectCompleted(r, Bounds{}, "thesis");
    EXPECT_EQ(r.summary["scene"].get<std::string>(), "thesis");
    EXPECT_EQ(r.summary["mission_draw"]["dot_order"].size(), 4u);
  }
}
