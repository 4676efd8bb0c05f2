// The draw mission under the simulated cell's faults, injected while it draws (22 s into the
// thesis cell's run, on its second line; the scenes are written here, from the defaults and
// one fault each): an occlusion of the pen's band in camera 1 for 0.5 s is ridden out (the
// robot holds, the mark is found again, the drawing completes within the default bounds); a
// 90 N force spike trips the e-stop within one tick (exit 4); a drive fault, a lost heartbeat,
// lost CAN frames (the drives' SYNC consumers report the missing SYNCs, EMCY 0x8100) and a
// camera that stops sending stop the robot (exit 1) with the cause in
// summary.json and on stderr; NaN in the wrench stops it too (the card's watchdog bit: a sensor
// fault, exit 1); an occlusion that outlasts the hold's timeout (2 s) makes the mission lift
// the pen and give up (exit 1). Every stopped run leaves telemetry.csv complete up to the stop.
// A holder mark that camera 2 cannot see is named in the failure and the log, and every run
// leaves the acquisition's overlays.

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "cell/thesis_cell.hpp"
#include "hal/sim/scene.hpp"
#include "support/mission_run.hpp"

using namespace vgfc::test;

namespace {

std::string writeScene(const std::string& dir, const std::string& name, const std::string& fault) {
  const std::string path = dir + "/" + name + ".json";
  std::ofstream f(path);
  f << "{ \"name\": \"" << name << "\", \"faults\": [ " << fault << " ] }\n";
  return path;
}

}  // namespace

TEST(DrawMission, FaultsWhileDrawing) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  char tmp[] = "/tmp/vgfc-mission-scenes-XXXXXX";
  ASSERT_NE(mkdtemp(tmp), nullptr);
  const std::string d = tmp;
  struct Case {
    const char* name;
    std::string fault;
    int exit_code;
    std::vector<std::string> kinds;  // acceptable fault kinds (empty: no fault)
  };
  const std::vector<Case> cases = {
      // While the pen moves along the first line: the draw phase starts at about 20 s with the
      // contact stiffness probe at the first dot (the arm at rest), then the lines; the
      // rectangle covers the tip's path in camera 1 from 22 to 29 s (u 125-147, v 105-155 px).
      {"occlusion", R"({"kind": "camera_occlusion", "camera": 1, "from_s": 24.0, "to_s": 24.5, "rect_px": [110, 95, 175, 165]})", 0, {}},
      {"force_spike", R"({"kind": "force_spike", "from_s": 22.0, "to_s": 22.02, "force_n": [0, 0, 90]})", 4, {"force_limit"}},
      {"wrench_nan", R"({"kind": "wrench_nan", "from_s": 22.0, "to_s": 22.1})", 1, {"force_sensor"}},
      {"drive_fault", R"({"kind": "drive_fault", "t_s": 22.0, "joint": 3, "emcy_code": 8976})", 1, {"drive_emergency", "drive_fault"}},
      {"heartbeat", R"({"kind": "heartbeat_lost", "t_s": 22.0, "joint": 2})", 1, {"heartbeat_lost"}},
      {"can_frames", R"({"kind": "can_lost_frames", "t_s": 22.0, "count": 21})", 1, {"drive_feedback_lost", "bus_error", "drive_emergency"}},
      {"camera_drop", R"({"kind": "camera_drop", "camera": 2, "from_s": 22.0, "to_s": 23.0})", 1, {"camera_watchdog"}},
      {"occlusion_long", R"({"kind": "camera_occlusion", "camera": 1, "from_s": 22.0, "to_s": 32.0, "rect_px": [120, 110, 170, 150]})", 1, {"mission_failed"}},
  };
  std::vector<MissionRun> runs;
  for (const Case& c : cases) runs.emplace_back(writeScene(d, c.name, c.fault), 1);
  runAll(&runs);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const MissionRun& r = runs[i];
    SCOPED_TRACE(std::string(c.name) + " in " + r.dir);
    printRun(c.name, r);
    ASSERT_TRUE(r.has_summary) << r.log;
    const nlohmann::json& s = r.summary;
    EXPECT_EQ(r.exit_code, c.exit_code) << r.log.substr(r.log.size() > 1500 ? r.log.size() - 1500 : 0);
    EXPECT_EQ(s["exit_code"].get<int>(), c.exit_code);
    if (c.kinds.empty()) {
      expectCompleted(r, Bounds{}, c.name);
      EXPECT_GE(s["mission_draw"]["phases"]["draw"]["holds"].get<int>(), 1);
      EXPECT_GE(s["mission_draw"]["reacquired"]["tip_mark"].get<int>(), 1);
      EXPECT_LT(s["mission_draw"]["phases"]["draw"]["held_s"].get<double>(), 1.0);
      continue;
    }
    ASSERT_TRUE(s["fault"].is_object());
    const std::string kind = s["fault"]["kind"].get<std::string>();
    EXPECT_NE(std::find(c.kinds.begin(), c.kinds.end(), kind), c.kinds.end()) << kind;
    EXPECT_NE(r.log.find("fault " + kind), std::string::npos) << "the console (stderr) names the cause";
    EXPECT_FALSE(s["ok"].get<bool>());
    const double t_fault = s["fault"]["t_s"].get<double>();
    EXPECT_GE(t_fault, 22.0);
    if (std::string(c.name) == "occlusion_long") {
      // The hold times out: the mission lifts the pen off the board, then gives up.
      const std::string failure = s["mission_draw"]["failure"].get<std::string>();
      EXPECT_NE(failure.find("not found again"), std::string::npos) << failure;
      EXPECT_NE(failure.find("retracted"), std::string::npos) << failure;
      EXPECT_NEAR(s["mission_draw"]["phases"]["draw"]["held_s"].get<double>(), 2.0, 0.05);
    }
    if (std::string(c.name) == "force_spike") {
      EXPECT_LE(t_fault, 22.0 + 1.0 / 250.0 + 1e-9) << "within one tick";
    }
    // The robot stopped: the mission was stopped in the draw phase (or its retract).
    EXPECT_TRUE(s["mission_draw"]["stopped_by_firmware"].get<bool>());
    // Complete telemetry up to the stop: one row per tick, the last at the end of the run.
    const std::vector<double> t = readCsv(r.dir + "/telemetry.csv")["t_s"];
    ASSERT_FALSE(t.empty());
    EXPECT_EQ(t.size(), s["loop"]["ticks"].get<std::uint64_t>());
    EXPECT_GE(t.back(), t_fault);
  }
}

// Acquisition that explains itself: camera 2 never sees one of the holder's marks, under an
// occlusion for the whole run, or behind the raised edge of a board tilted 4 deg towards the
// cameras (tests/scenes/tilted_4deg_towards_cameras.json: its edge truly hides mark 2 from
// camera 2 at the park pose). The mission gives up in acquire once the whole-frame search has
// looked for 1.5 s, within 3 s of the acquisition's start, naming the mark and the camera, and
// leaves both overlays in the run directory, as every run does.
TEST(DrawMission, AcquisitionNamesTheMarkACameraCannotSee) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  char tmp[] = "/tmp/vgfc-mission-acquire-XXXXXX";
  ASSERT_NE(mkdtemp(tmp), nullptr);
  const std::string d = tmp;
  const vgfc::StereoRig rig = vgfc::cell::defaultRig();
  const vgfc::sim::CellScene scene = vgfc::sim::defaultScene();
  const vgfc::Pose t_b_o = vgfc::cell::holderOnTable(scene.pen_xy_m, scene.pen_yaw_rad);
  const auto marks = vgfc::cell::holderMarks();
  const std::vector<int> hidden = {0, 2, 2};  // occluded 0, occluded 2, behind the board 2
  std::vector<MissionRun> runs;
  for (std::size_t h = 0; h + 1 < hidden.size(); ++h) {
    const int m = hidden[h];
    const vgfc::Vec2 uv = rig.projectBase(1, t_b_o * vgfc::Vec3(marks[m].x(), marks[m].y(), 0.0));
    char fault[200];
    std::snprintf(fault, sizeof fault,
                  R"({"kind": "camera_occlusion", "camera": 2, "from_s": 0.0, "to_s": 100.0, "rect_px": [%d, %d, %d, %d]})",
                  static_cast<int>(uv.x()) - 3, static_cast<int>(uv.y()) - 3, static_cast<int>(uv.x()) + 4,
                  static_cast<int>(uv.y()) + 4);
    runs.emplace_back(writeScene(d, "hidden_mark_" + std::to_string(m), fault), 1);
  }
  runs.emplace_back("tests/scenes/tilted_4deg_towards_cameras.json", 1);
  runs.emplace_back("", 1);  // the default cell: the overlays of a run that goes on
  runAll(&runs);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const MissionRun& r = runs[i];
    SCOPED_TRACE(r.dir);
    ASSERT_TRUE(r.has_summary) << r.log;
    printf("run %zu (%s): exit %d\n", i, r.scene.c_str(), r.exit_code);
    for (const char* png : {"/acquire_cam1.png", "/acquire_cam2.png"}) {
      const cv::Mat m = cv::imread(r.dir + png, cv::IMREAD_COLOR);
      ASSERT_FALSE(m.empty()) << png;
      EXPECT_EQ(m.cols, 320);
      EXPECT_EQ(m.rows, 240);
    }
    if (i == hidden.size()) continue;
    const nlohmann::json& s = r.summary;
    EXPECT_EQ(r.exit_code, 1);
    const std::string failure = s["mission_draw"]["failure"].get<std::string>();
    const std::string named = "holder mark " + std::to_string(hidden[i]) + " not found in camera 2";
    EXPECT_NE(failure.find(named), std::string::npos) << failure;
    EXPECT_NE(r.log.find(named), std::string::npos) << "the log names it too";
    const auto& acquire = s["mission_draw"]["phases"]["acquire"];
    const double t_fail = s["fault"]["t_s"].get<double>() - acquire["start_s"].get<double>();
    printf("hidden mark %d: failed %.2f s into the acquisition: %s\n", hidden[i], t_fail, failure.c_str());
    EXPECT_LT(t_fail, 3.0) << "within 3 s of the acquisition's start";
  }
}
