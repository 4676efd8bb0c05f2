// The draw mission's on-line calibration from the gripper's dots (docs/calibration.md,
// "On-line calibration"), end to end on the simulated cell: a camera knocked by 0.5 deg and
// 5 mm at 22 s, while the pen draws, is detected within 1 s (on the mission's clock against the
// scene's instant), the mission switches to the on-line estimate and still meets 1.5 x the
// default bounds, and the final T_c1_b is near where camera 1 truly is; the same bump in other
// directions and on camera 2 (seeded); and without a bump the change test stays silent.

#include <cmath>
#include <fstream>
#include <random>

#include "support/mission_run.hpp"

using namespace vgfc::test;

namespace {

std::string bumpScene(const std::string& dir, int camera, unsigned seed) {
  // 0.5 deg about a random axis and 5 mm along a random direction, in the camera's frame.
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  double r[3], s[3], nr = 0, ns = 0;
  for (int i = 0; i < 3; ++i) {
    r[i] = n(rng);
    s[i] = n(rng);
    nr += r[i] * r[i];
    ns += s[i] * s[i];
  }
  const std::string path = dir + "/bump_" + std::to_string(camera) + "_" + std::to_string(seed) + ".json";
  std::ofstream f(path);
  f << "{ \"name\": \"bump\", \"faults\": [ { \"kind\": \"camera_bump\", \"camera\": " << camera
    << ", \"t_s\": 22.0, \"rot_deg\": [" << 0.5 * r[0] / std::sqrt(nr) << ", " << 0.5 * r[1] / std::sqrt(nr) << ", "
    << 0.5 * r[2] / std::sqrt(nr) << "], \"shift_m\": [" << 0.005 * s[0] / std::sqrt(ns) << ", "
    << 0.005 * s[1] / std::sqrt(ns) << ", " << 0.005 * s[2] / std::sqrt(ns) << "] } ] }\n";
  return path;
}

}  // namespace

TEST(DrawMission, OnlineCalibrationDetectsACameraBump) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  char tmp[] = "/tmp/vgfc-online-calib-XXXXXX";
  ASSERT_NE(mkdtemp(tmp), nullptr);
  const std::string d = tmp;
  std::vector<MissionRun> runs;
  runs.emplace_back("tests/scenes/camera_bump.json", 1);
  runs.emplace_back("tests/scenes/camera_bump.json", 2);
  runs.emplace_back(bumpScene(d, 1, 7), 3);
  runs.emplace_back(bumpScene(d, 2, 8), 4);
  runs.emplace_back("", 5);  // no bump
  runAll(&runs);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const MissionRun& r = runs[i];
    const std::string label = (r.scene.empty() ? std::string("default") : r.scene) + " seed " + std::to_string(r.seed);
    ASSERT_TRUE(r.has_summary) << label << "\n" << r.log;
    printRun(label.c_str(), r);
    const double detected = num(r.summary, "calib.online.bump_detected_s");
    std::printf("  %s: detected %.3f s, T_c1_b err %.2f mm %.3f deg, updates %.0f\n", label.c_str(), detected,
                num(r.summary, "calib.online.T_c1_b_err.mm"), num(r.summary, "calib.online.T_c1_b_err.deg"),
                num(r.summary, "calib.online.updates"));
    EXPECT_GT(num(r.summary, "calib.online.updates"), 500) << label;
    if (i == runs.size() - 1) {
      expectCompleted(r, Bounds{}, label.c_str());
      EXPECT_TRUE(std::isnan(detected)) << label << ": a false alarm at " << detected << " s";
      EXPECT_LT(num(r.summary, "calib.online.T_c1_b_err.mm"), 3.0) << label;
      EXPECT_LT(num(r.summary, "calib.online.T_c1_b_err.deg"), 0.1) << label;
      continue;
    }
    expectCompleted(r, Bounds{}.scaled(1.5), label.c_str());
    const double bump = num(r.summary, "calib.online.bump_true_s");
    EXPECT_GE(detected, bump) << label;
    EXPECT_LE(detected, bump + 1.0) << label;
    EXPECT_EQ(num(r.summary, "calib.online.bump_camera"), i == 3 ? 2 : 1) << label;
    EXPECT_TRUE(r.summary["calib"]["online"]["in_use"].get<bool>()) << label;
    // Where the camera truly is after the bump, from 8 s of drawing frames after it.
    EXPECT_LT(num(r.summary, "calib.online.T_c1_b_err.mm"), 5.0) << label;
    EXPECT_LT(num(r.summary, "calib.online.T_c1_b_err.deg"), 0.2) << label;
  }
}

// --calib-rough: the rig off by 2 deg and 2 cm per camera (drawn from the seed); the arm shows
// the gripper's dots to the cameras at a few poses, then the mission grasps and draws within
// the default bounds, and the final T_c1_b is within 3 mm and 0.1 deg of the truth.
TEST(DrawMission, RoughCalibrationCalibratesItselfOnLine) {
  ASSERT_EQ(access(kFirmware.c_str(), X_OK), 0) << kFirmware << " is not built (make all)";
  std::vector<MissionRun> runs;
  for (std::uint64_t seed : {11, 12, 13}) runs.emplace_back("", seed, std::vector<std::string>{"--calib-rough"});
  runs.emplace_back("tests/scenes/tilted_8deg.json", 14, std::vector<std::string>{"--calib-rough"});
  runAll(&runs);
  for (const MissionRun& r : runs) {
    const std::string label = (r.scene.empty() ? std::string("default") : r.scene) + " rough seed " + std::to_string(r.seed);
    ASSERT_TRUE(r.has_summary) << label << "\n" << r.log;
    printRun(label.c_str(), r);
    std::printf("  %s: self-calibration %.0f poses, %.1f-%.1f s; T_c1_b err %.2f mm %.3f deg\n", label.c_str(),
                num(r.summary, "calib.online.self_calibration.poses_visited"),
                num(r.summary, "calib.online.self_calibration.start_s"),
                num(r.summary, "calib.online.self_calibration.end_s"), num(r.summary, "calib.online.T_c1_b_err.mm"),
                num(r.summary, "calib.online.T_c1_b_err.deg"));
    expectCompleted(r, Bounds{}, label.c_str());
    EXPECT_TRUE(r.summary["calib"]["online"]["rough_start"].get<bool>()) << label;
    EXPECT_LT(num(r.summary, "calib.online.T_c1_b_err.mm"), 3.0) << label;
    EXPECT_LT(num(r.summary, "calib.online.T_c1_b_err.deg"), 0.1) << label;
    EXPECT_TRUE(std::isnan(num(r.summary, "calib.online.bump_detected_s"))) << label;
  }
}
