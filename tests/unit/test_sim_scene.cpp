// The scene file (docs/simulator.md, hal/sim/scene.hpp): its defaults are the thesis cell of
// cell/thesis_cell.hpp, every key is optional, the printed scene reads back to the same bytes,
// and every bad key, type or value is refused with a message that names the key path.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "hal/sim/scene.hpp"
#include "hal/sim/scripted_console.hpp"

namespace vgfc {
namespace {

using sim::CellScene;

TEST(SimScene, DefaultsAreTheThesisCell) {
  const CellScene s = sim::defaultScene();
  const StereoRig rig = cell::defaultRig();
  for (int k = 0; k < 2; ++k) EXPECT_EQ(s.rig.cam[k].K, cell::thesisCamera(k).K);
  EXPECT_EQ(s.rig.cam[0].K(0, 0), 816.5573);  // section 3.1
  EXPECT_EQ(s.rig.T_c1_c2.matrix(), cell::thesisT_c1_c2().matrix());
  EXPECT_EQ(s.rig.T_c1_b.matrix(), rig.T_c1_b.matrix());
  EXPECT_EQ(s.rig.width, 320);
  EXPECT_EQ(s.rig.height, 240);
  EXPECT_EQ(s.fps, 30.0);
  EXPECT_NEAR(s.rig.T_c1_c2.translation().norm(), 0.7458, 1e-3);  // the 0.7 m baseline
  const Vec3 p = cell::thesisBoardPlane();
  EXPECT_EQ(s.plane.p1, p.x());
  EXPECT_EQ(s.plane.p2, p.y());
  EXPECT_EQ(s.plane.p4, p.z());
  EXPECT_EQ(s.stiffness_n_per_m, 400.0);
  EXPECT_EQ(s.force_ref_n, 2.0);
  EXPECT_EQ(s.rate_hz, 250);
  EXPECT_EQ(s.robot_lag_s, 0.1);
  EXPECT_EQ(s.T_g_t.matrix(), cell::targetOnGripper().matrix());
  EXPECT_FALSE(s.target_mounted);
  std::string error;
  EXPECT_TRUE(sim::validScene(s, "defaults", &error)) << error;
  // An empty file is the defaults.
  CellScene e = sim::defaultScene();
  ASSERT_TRUE(sim::parseScene("{}", "empty.json", &e, &error)) << error;
  EXPECT_EQ(sim::sceneToJson(e), sim::sceneToJson(s));
}

// The dots lie where the cameras see the tool (thesis_cell.hpp) and are listed along the
// shortest open path from the dot nearest the pen (docs/simulator.md), by brute force.
TEST(SimScene, DefaultDotsAreSeenAndListedAlongTheShortestPath) {
  const CellScene s = sim::defaultScene();
  ASSERT_EQ(s.dots_xy_m.size(), 4u);
  for (const Vec2& d : s.dots_xy_m) {
    EXPECT_GE(d.x(), cell::kWorkXMin);
    EXPECT_LE(d.x(), cell::kWorkXMax);
    EXPECT_LE(std::abs(d.y()), cell::kWorkYHalf);
  }
  std::vector<int> order(s.dots_xy_m.size());
  std::iota(order.begin(), order.end(), 0);
  std::size_t nearest = 0;
  for (std::size_t i = 0; i < s.dots_xy_m.size(); ++i)
    if ((s.dots_xy_m[i] - s.pen_xy_m).norm() < (s.dots_xy_m[nearest] - s.pen_xy_m).norm()) nearest = i;
  EXPECT_EQ(nearest, 0u);
  auto length = [&](const std::vector<int>& o) {
    double l = 0;
    for (std::size_t i = 0; i + 1 < o.size(); ++i) l += (s.dots_xy_m[o[i + 1]] - s.dots_xy_m[o[i]]).norm();
    return l;
  };
  const double listed = length(order);
  do {
    if (order[0] == 0 && order != std::vector<int>{0, 1, 2, 3}) {
      EXPECT_GT(length(order), listed + 1e-3);
    }
  } while (std::next_permutation(order.begin(), order.end()));
}

TEST(SimScene, PrintedSceneReadsBackToTheSameBytes) {
  CellScene s = sim::defaultScene();
  std::string error;
  const char* text = R"({"name": "tilted", "seed": 7,
    "rig": {"pixel_noise": 4.0, "phase_ms": [3, 20], "dist1": [-0.1, 0.01]},
    "pen": {"xy_m": [0.93, -0.1], "yaw_deg": 25, "grasp_offset_m": [0.001, 0, 0]},
    "board": {"plane": [0.1, -0.05, 1.2], "dots_xy_m": [[0.95, 0.0], [1.1, 0.1], [1.15, 0.0]]},
    "contact": {"mu": 0.2, "mu_static": 0.4},
    "force_sensor": {"noise_n": 1.0},
    "controller": {"rate_hz": 15, "force_ref_n": 3},
    "target": {"mounted": true, "inner_corners": [7, 6]},
    "faults": [{"kind": "camera_drop", "camera": 2, "from_s": 1, "to_s": 2},
               {"kind": "camera_occlusion", "camera": 1, "from_s": 3, "to_s": 4, "rect_px": [10, 20, 100, 80]},
               {"kind": "force_spike", "from_s": 5, "to_s": 5.01, "force_n": [0, 0, 80]},
               {"kind": "wrench_nan", "from_s": 6, "to_s": 6.5},
               {"kind": "can_lost_frames", "t_s": 7, "count": 12},
               {"kind": "drive_fault", "t_s": 8, "joint": 3, "emcy_code": 8976},
               {"kind": "heartbeat_lost", "t_s": 9, "joint": 6}]})";
  ASSERT_TRUE(sim::parseScene(text, "tilted.json", &s, &error)) << error;
  EXPECT_EQ(s.name, "tilted");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.rate_hz, 15);
  EXPECT_NEAR(s.pen_yaw_rad, 25 * kRadPerDeg, 1e-15);
  EXPECT_EQ(s.dots_xy_m.size(), 3u);
  ASSERT_EQ(s.faults.size(), 7u);
  EXPECT_EQ(s.faults[5].kind, sim::FaultKind::kDriveFault);
  EXPECT_EQ(s.faults[5].joint, 3);
  EXPECT_EQ(s.faults[1].rect_px[2], 100);
  EXPECT_EQ(s.rig.cam[0].k1, -0.1);
  const std::string once = sim::sceneToJson(s);
  CellScene back = sim::defaultScene();
  ASSERT_TRUE(sim::parseScene(once, "dump.json", &back, &error)) << error;
  EXPECT_EQ(sim::sceneToJson(back), once);
  EXPECT_EQ(back.rig.T_c1_b.matrix(), s.rig.T_c1_b.matrix());
}

TEST(SimScene, BadInputNamesTheKey) {
  struct Case {
    const char* json;
    const char* says;
  };
  const Case cases[] = {
      {R"({"rigg": {}})", "bad.json: rigg: unknown key"},
      {R"({"console_script": {"t_s": 1}})", "bad.json: console_script: expected an array of at most 100000"},
      {R"({"console_script": [{"t_s": 1}]})", "bad.json: console_script[0]: expected {\"t_s\": seconds"},
      {R"({"console_script": [{"t_s": 2, "line": "a"}, {"t_s": 1, "line": "b"}]})",
       "bad.json: console_script[1].t_s: expected the lines in time order"},
      {R"({"console_script": [{"t_s": 1, "line": "a\nb"}]})", "bad.json: console_script[0].line: expected one line"},
      {R"({"console_script": [{"t_s": -1, "line": "a"}]})", "bad.json: console_script[0].t_s: expected a number in [0, "},
      {R"({"rig": {"fsp": 30}})", "bad.json: rig.fsp: unknown key"},
      {R"({"rig": {"fps": "thirty"}})", "bad.json: rig.fps: expected a number"},
      {R"({"rig": {"fps": 500}})", "bad.json: rig.fps: expected a number in [1, 120]"},
      {R"({"rig": {"width": 321}})", "bad.json: rig.width: expected an even width"},
      {R"({"rig": {"K1": [[1, 0], [0, 1]]}})", "bad.json: rig.K1: expected a 3x3 matrix"},
      {R"({"rig": {"K1": [[800, 0, 160], [0, 800, 120], [0, 0, 2]]}})", "bad.json: rig.K1: expected an intrinsic matrix"},
      {R"({"rig": {"T_c1_b": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}})",
       "bad.json: rig.T_c1_b: the rotation block is not a rotation"},
      {R"({"rig": {"phase_ms": [0, 40]}})", "bad.json: rig.phase_ms[1]: expected a phase shorter than one frame"},
      {R"({"seed": -1})", "bad.json: seed: expected an integer"},
      {R"({"pen": {"xy_m": [1.07, 0.07]}})", "bad.json: pen.xy_m: expected the pen's holder beside the board"},
      {R"({"pen": {"yaw_deg": 400}})", "bad.json: pen.yaw_deg: expected a number in [-180, 180]"},
      {R"({"board": {"plane": [0.9, 0, 1.2]}})", "bad.json: board.plane: expected a board tilted less than 30 deg"},
      {R"({"board": {"dots_xy_m": [[0.96, 0.0]]}})", "bad.json: board.dots_xy_m: expected an array of 2 to 12 dots"},
      {R"({"board": {"dots_xy_m": [[0.96, 0.0], [2.0, 0.0]]}})", "bad.json: board.dots_xy_m[1]: expected a dot on the board"},
      {R"({"board": {"dots_xy_m": [[0.96, 0.0], [1.0, "y"]]}})", "bad.json: board.dots_xy_m[1][1]: expected a number"},
      {R"({"contact": {"mu": 0.5, "mu_static": 0.3}})", "bad.json: contact.mu_static: expected mu_static >= mu"},
      {R"({"contact": {"stiffness_n_per_m": 0}})", "bad.json: contact.stiffness_n_per_m: expected a number in [1, 1e+06]"},
      {R"({"controller": {"rate_hz": 2.5}})", "bad.json: controller.rate_hz: expected an integer in [1, 1000]"},
      {R"({"target": {"mounted": 1}})", "bad.json: target.mounted: expected true or false"},
      {R"({"target": {"inner_corners": [9]}})", "bad.json: target.inner_corners: expected [cols, rows]"},
      {R"({"faults": {}})", "bad.json: faults: expected an array"},
      {R"({"faults": [{"kind": "meteor"}]})", "bad.json: faults[0].kind: unknown fault kind 'meteor'"},
      {R"({"faults": [{"kind": "camera_drop", "camera": 3, "from_s": 1, "to_s": 2}]})",
       "bad.json: faults[0].camera: expected an integer in [1, 2]"},
      {R"({"faults": [{"kind": "camera_drop", "camera": 1, "from_s": 2, "to_s": 1}]})",
       "bad.json: faults[0].to_s: expected to_s > from_s"},
      {R"({"faults": [{"kind": "wrench_nan", "from_s": 1}]})", "bad.json: faults[0]: a wrench_nan fault needs from_s and to_s"},
      {R"({"faults": [{"kind": "heartbeat_lost", "t_s": 1, "joint": 7}]})", "bad.json: faults[0].joint: expected an integer in [1, 6]"},
      {R"({"faults": [{"kind": "drive_fault", "t_s": 1, "joint": 2, "colour": 1}]})", "bad.json: faults[0].colour: unknown key"},
      {R"({"faults": [{"kind": "camera_occlusion", "camera": 1, "from_s": 1, "to_s": 2, "rect_px": [5, 5, 1, 9]}]})",
       "bad.json: faults[0].rect_px: expected x1 > x0 and y1 > y0"},
      {R"({"rig": )", "bad.json: invalid JSON"},
  };
  for (const Case& c : cases) {
    CellScene s = sim::defaultScene();
    const std::string before = sim::sceneToJson(s);
    std::string error;
    EXPECT_FALSE(sim::parseScene(c.json, "bad.json", &s, &error)) << c.json;
    EXPECT_NE(error.find(c.says), std::string::npos) << "got: " << error << "\nwanted: " << c.says;
    EXPECT_EQ(sim::sceneToJson(s), before) << "a refused scene changed the scene";
  }
  std::string error;
  CellScene s;
  EXPECT_FALSE(sim::loadScene("/nonexistent/scene.json", &s, &error));
  EXPECT_NE(error.find("/nonexistent/scene.json"), std::string::npos) << error;
}

// The scripted console types each line once the lockstep clock reaches its time, Enter
// included, in pieces when the reader's buffer is small, and is closed after the last one.
TEST(SimScene, TheScriptedConsoleTypesEachLineAtItsSimulatedTime) {
  CellScene s = sim::defaultScene();
  std::string error;
  ASSERT_TRUE(sim::parseScene(R"({"console_script": [{"t_s": 0.5, "line": "status"}, {"t_s": 0.5, "line": "perf"},
                                                     {"t_s": 2, "line": "param get SAFE_FORCE_MAX"}]})",
                              "c.json", &s, &error))
      << error;
  ASSERT_EQ(s.console_script.size(), 3u);
  const CellScene again = [&] {
    CellScene t = sim::defaultScene();
    EXPECT_TRUE(sim::parseScene(sim::sceneToJson(s), "c.json", &t, &error)) << error;
    return t;
  }();
  ASSERT_EQ(again.console_script.size(), 3u);
  EXPECT_EQ(again.console_script[2].line, "param get SAFE_FORCE_MAX");

  hal::SteppedClock clock(1'000'000'000);  // the script counts from the clock's time at open
  sim::ScriptedConsole port(&clock, s.console_script);
  unsigned char buf[64];
  std::string typed;
  auto readAll = [&](int max) {
    for (int n; (n = port.read(buf, max)) > 0;) typed.append(reinterpret_cast<char*>(buf), static_cast<std::size_t>(n));
  };
  clock.sleepUntil(1'499'999'999);
  readAll(64);
  EXPECT_EQ(typed, "");
  clock.sleepUntil(1'500'000'000);
  readAll(4);
  EXPECT_EQ(typed, "status\nperf\n");
  clock.sleepUntil(2'999'000'000);
  readAll(64);
  EXPECT_EQ(typed, "status\nperf\n");
  EXPECT_EQ(port.linesTyped(), 2u);
  clock.sleepUntil(3'000'000'000);
  readAll(64);
  EXPECT_EQ(typed, "status\nperf\nparam get SAFE_FORCE_MAX\n");
  EXPECT_EQ(port.read(buf, 64), -1);  // the operator has left
}

}  // namespace
}  // namespace vgfc
