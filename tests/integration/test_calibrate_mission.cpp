// The calibrate mission end to end, as `make run` does it (its acceptance test, docs/calibration.md): on the sim
// board, `vgfc --mission calibrate --out DIR` and then `vgfc-calibrate DIR/dataset` recover the
// simulator's rig, read from `vgfc --dump-scene` (the truth the controller never sees): focal
// lengths within 0.5%, principal points within 3 px, T_c1_b within 5 mm and 0.3 deg, T_c1_c2
// within 3 mm and 0.2 deg.
// Runs: the default scene (the thesis cell, which the mission's nominal model matches) on seeds
// 1-3, and a perturbed cell on seed 4 whose cameras and target mount are off the nominal model
// the mission plans with (camera 1 turned 0.3 deg and moved 1 cm, focal lengths 1% and principal
// points 3 px off, the target mount 3 mm and 1 deg off): the calibration must find the
// simulator's rig, not the nominal one. All 25 planned poses; two runs at a time (2 cores).
// vgfc-calibrate runs with the thesis' camera model, as `make run` does: the simulated cameras
// are the thesis' (K with 1-2 px of skew, no distortion), which the defaults (skew 0, k1 k2)
// cannot fit (principal points 9 px and T_c1_b 40 mm off, docs/results/calibration.md); with
// the defaults the tool says so (the skew's score test), with the thesis' model it is silent.
// `make test` builds build/sim/vgfc and build/tools/vgfc-calibrate before it runs this.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "io/calib_file.hpp"
#include "io/dataset.hpp"
#include "io/json.hpp"
#include "math/pose.hpp"
#include "math/rotation.hpp"

extern char** environ;

namespace vgfc {
namespace {

namespace fs = std::filesystem;

const char* const kFirmware = "build/sim/vgfc";
const char* const kCalibrate = "build/tools/vgfc-calibrate";

// Starts a process with stdout and stderr into files; returns its pid (or -1).
pid_t spawn(const std::vector<std::string>& args, const std::string& out, const std::string& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

int waitFor(pid_t pid) {
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

Mat3 readMat3(const io::Json& j) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  return m;
}
Pose readPose(const io::Json& j) {
  Mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = j[r][c].get<double>();
  Pose p;
  EXPECT_TRUE(poseFromMatrix(m, &p, 1e-6));
  return p;
}
io::Json poseJson(const Pose& p) {
  io::Json rows = io::Json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({p.matrix()(r, 0), p.matrix()(r, 1), p.matrix()(r, 2), p.matrix()(r, 3)});
  return rows;
}

struct MissionRun {
  std::string name;
  int seed = 1;
  std::string scene;  // empty: the default scene
  std::string dir;
  int firmware_exit = -1, calibrate_exit = -1;
  double wall_s = 0.0;
};

std::vector<std::string> withScene(std::vector<std::string> args, const MissionRun& r) {
  args.push_back("--seed");
  args.push_back(std::to_string(r.seed));
  if (!r.scene.empty()) {
    args.push_back("--scene");
    args.push_back(r.scene);
  }
  return args;
}

// The perturbed cell: the default scene with its rig and target mount moved off the nominal.
std::string writePerturbedScene(const std::string& dir) {
  const std::string defaults = dir + "/default_scene.json";
  EXPECT_EQ(waitFor(spawn({kFirmware, "--dump-scene"}, defaults, dir + "/dump.err")), 0);
  io::Json s = io::parseJson(slurp(defaults), defaults);
  io::Json& rig = s["rig"];
  Mat3 k1 = readMat3(rig["K1"]), k2 = readMat3(rig["K2"]);
  k1(0, 0) *= 1.01;
  k1(1, 1) *= 1.01;
  k1(0, 2) += 3.0;
  k2(1, 1) *= 0.99;
  k2(1, 2) -= 3.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      rig["K1"][r][c] = k1(r, c);
      rig["K2"][r][c] = k2(r, c);
    }
  const double deg = kRadPerDeg;
  // Camera 1 turned 0.3 deg and moved 1 cm in the base frame; camera 2 follows it by T_c1_c2,
  // itself moved 2 mm.
  const Pose T_b_c1 = readPose(rig["T_c1_b"]).inverse();
  const Pose moved = makePose(rotationFromAngleAxis(Vec3(0.2, -0.5, 0.3).normalized() * 0.3 * deg) * T_b_c1.linear(),
                              T_b_c1.translation() + Vec3(0.006, -0.005, 0.006));
  rig["T_c1_b"] = poseJson(moved.inverse());
  Pose T_c1_c2 = readPose(rig["T_c1_c2"]);
  T_c1_c2.translation() += Vec3(0.002, 0.0, -0.001);
  rig["T_c1_c2"] = poseJson(T_c1_c2);
  Pose T_g_t = readPose(s["target"]["T_g_t"]);
  T_g_t = makePose(rotationFromAngleAxis(Vec3(1, 1, 0).normalized() * 1.0 * deg) * T_g_t.linear(),
                   T_g_t.translation() + Vec3(0.003, -0.002, 0.001));
  s["target"]["T_g_t"] = poseJson(T_g_t);
  s["name"] = "perturbed";
  const std::string path = dir + "/perturbed_scene.json";
  std::ofstream(path) << s.dump(2) << "\n";
  return path;
}

class CalibrateMission : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/vgfc-test-calibrate-mission.XXXXXX";
    root_ = mkdtemp(tmpl);
    runs_ = {{"thesis", 1, "", ""}, {"thesis", 2, "", ""}, {"thesis", 3, "", ""},
             {"perturbed", 4, writePerturbedScene(root_), ""}};
    // Two at a time: the firmware run, then the calibration of each.
    for (std::size_t i = 0; i < runs_.size(); i += 2) {
      std::vector<pid_t> pids;
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t j = i; j < std::min(i + 2, runs_.size()); ++j) {
        MissionRun& r = runs_[j];
        r.dir = root_ + "/" + r.name + "_" + std::to_string(r.seed);
        fs::create_directories(r.dir);
        pids.push_back(spawn(withScene({kFirmware, "--mission", "calibrate", "--out", r.dir, "--quiet"}, r),
                             r.dir + ".vgfc.out", r.dir + ".vgfc.err"));
      }
      for (std::size_t j = i; j < std::min(i + 2, runs_.size()); ++j) {
        runs_[j].firmware_exit = waitFor(pids[j - i]);
        runs_[j].wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      }
      pids.clear();
      for (std::size_t j = i; j < std::min(i + 2, runs_.size()); ++j) {
        const MissionRun& r = runs_[j];
        pids.push_back(spawn({kCalibrate, r.dir + "/dataset", "-o", r.dir + "/calib.json", "--skew", "--no-distortion"},
                             r.dir + "/calib.out", r.dir + "/calib.err"));
        waitFor(spawn(withScene({kFirmware, "--dump-scene"}, r), r.dir + "/truth.json", r.dir + "/truth.err"));
      }
      for (std::size_t j = i; j < std::min(i + 2, runs_.size()); ++j) runs_[j].calibrate_exit = waitFor(pids[j - i]);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static std::string root_;
  static std::vector<MissionRun> runs_;
};
std::string CalibrateMission::root_;
std::vector<MissionRun> CalibrateMission::runs_;

TEST_F(CalibrateMission, WritesACompleteDatasetOfEveryPlannedPose) {
  for (const MissionRun& r : runs_) {
    SCOPED_TRACE(r.dir);
    ASSERT_EQ(r.firmware_exit, 0) << slurp(r.dir + ".vgfc.err");
    const io::Json summary = io::parseJson(slurp(r.dir + "/summary.json"), "summary.json");
    EXPECT_TRUE(summary["ok"].get<bool>());
    const io::Json& cal = summary["calibrate"];
    EXPECT_EQ(cal["captured"].get<int>(), cal["poses"].get<int>());
    EXPECT_EQ(cal["poses"].get<int>(), 25);
    EXPECT_EQ(summary["loop"]["heap_allocs_after_seal"].get<int>(), 0);
    const io::Dataset d = io::readDataset(r.dir + "/dataset");
    EXPECT_EQ(static_cast<int>(d.poses.size()), 25);
    EXPECT_EQ(d.target.cols, 9);
    std::printf("%s seed %d: %.1f s simulated, %d poses, %.1f s wall (two runs in parallel)\n", r.name.c_str(), r.seed,
                summary["sim_time_s"].get<double>(), cal["captured"].get<int>(), r.wall_s);
  }
}

TEST_F(CalibrateMission, CalibrationRecoversTheSimulatorsRig) {
  for (const MissionRun& r : runs_) {
    SCOPED_TRACE(r.dir);
    ASSERT_EQ(r.calibrate_exit, 0) << slurp(r.dir + "/calib.err");
    const io::CalibrationFile c = io::readCalibration(r.dir + "/calib.json");
    const io::Json truth = io::parseJson(slurp(r.dir + "/truth.json"), "truth.json");
    const Mat3 k_true[2] = {readMat3(truth["rig"]["K1"]), readMat3(truth["rig"]["K2"])};
    double f_err_pct = 0.0, pp_err_px = 0.0;
    for (int k = 0; k < 2; ++k) {
      const Mat3& K = c.rig.cam[k].K;
      for (int a = 0; a < 2; ++a) {
        f_err_pct = std::max(f_err_pct, 100.0 * std::abs(K(a, a) / k_true[k](a, a) - 1.0));
        pp_err_px = std::max(pp_err_px, std::abs(K(a, 2) - k_true[k](a, 2)));
      }
    }
    const PoseDistance c1b = poseDistance(c.rig.T_c1_b, readPose(truth["rig"]["T_c1_b"]));
    const PoseDistance c1c2 = poseDistance(c.rig.T_c1_c2, readPose(truth["rig"]["T_c1_c2"]));
    const PoseDistance tg = poseDistance(c.T_t_g.inverse(), readPose(truth["target"]["T_g_t"]));
    // vgfc-calibrate's count of the images it found the target in.
    const std::string log = slurp(r.dir + "/calib.err");
    const std::size_t at = log.find("target found in ");
    const std::string found = at == std::string::npos ? "?" : log.substr(at + 16, log.find('\n', at) - at - 16);
    std::printf(
        "%s seed %d: target found in %s; rms %.3f px, %d poses used; focal %.3f%%, principal point %.2f px, T_c1_b %.2f mm %.3f deg, "
        "T_c1_c2 %.2f mm %.3f deg, T_t_g %.2f mm %.3f deg\n",
        r.name.c_str(), r.seed, found.c_str(), c.rms_px, static_cast<int>(c.poses_used.size()), f_err_pct, pp_err_px,
        1e3 * c1b.translation_m, c1b.rotation_rad * kDegPerRad, 1e3 * c1c2.translation_m,
        c1c2.rotation_rad * kDegPerRad, 1e3 * tg.translation_m, tg.rotation_rad * kDegPerRad);
    if (r.name == "perturbed") {  // the truth is away from the model the mission planned with
      const PoseDistance off = poseDistance(readPose(truth["rig"]["T_c1_b"]), cell::defaultRig().T_c1_b);
      EXPECT_GT(off.translation_m, 0.005);
      EXPECT_GT(off.rotation_rad, 0.2 * kRadPerDeg);
      EXPECT_GT(std::abs(k_true[0](0, 2) - cell::defaultRig().cam[0].K(0, 2)), 2.0);
    }
    EXPECT_LT(f_err_pct, 0.5);
    EXPECT_LT(pp_err_px, 3.0);
    EXPECT_LT(c1b.translation_m, 0.005);
    EXPECT_LT(c1b.rotation_rad, 0.3 * kRadPerDeg);
    EXPECT_LT(c1c2.translation_m, 0.003);
    EXPECT_LT(c1c2.rotation_rad, 0.2 * kRadPerDeg);
  }
}

TEST_F(CalibrateMission, TheDefaultsNameTheCellsSkew) {
  const MissionRun& r = runs_.front();
  ASSERT_EQ(r.calibrate_exit, 0) << slurp(r.dir + "/calib.err");
  EXPECT_EQ(slurp(r.dir + "/calib.err").find("unmodelled"), std::string::npos) << slurp(r.dir + "/calib.err");
  const int code = waitFor(spawn({kCalibrate, r.dir + "/dataset", "-o", r.dir + "/calib_defaults.json"}, r.dir + "/defaults.out",
                                 r.dir + "/defaults.err"));
  const std::string log = slurp(r.dir + "/defaults.err");
  EXPECT_EQ(code, 0) << log;
  EXPECT_NE(log.find("warning: the residuals show an unmodelled skew (a sheared pixel grid): --skew would lower the rms"),
            std::string::npos)
      << log;
}

}  // namespace
}  // namespace vgfc
