// The sim board's binary with scene files (docs/firmware.md, docs/simulator.md, docs/mission.md): --dump-scene prints a valid
// scene that reads back to the same bytes (and mounts the target for --mission calibrate); a
// bad scene exits 2 naming the file and the key; the scene's controller section sets the loop
// rate and the force reference; two runs of one scene and seed write byte-identical telemetry
// and another seed does not; the process allocates nothing after the seal however long it
// runs; each fault scene of tests/scenes ends the run with its fault in summary.json and the
// exit code of its severity. `make test` builds build/sim/vgfc before it runs this.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>
#include <unistd.h>

namespace {

const std::string kSim = "build/sim/vgfc";

std::string readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Every run directory the tests make, removed when the binary exits.
struct TempDirs {
  std::vector<std::string> dirs;
  ~TempDirs() {
    for (const std::string& d : dirs) std::system(("rm -rf " + d).c_str());
  }
};
TempDirs g_temp_dirs;

std::string tempDir() {
  char dir[] = "/tmp/vgfc-sim-XXXXXX";
  EXPECT_NE(mkdtemp(dir), nullptr);
  g_temp_dirs.dirs.emplace_back(dir);
  return dir;
}

struct Outcome {
  int code = -1;
  std::string out, err;
};

// Runs the sim binary with the arguments (shell words), stdout and stderr captured.
Outcome vgfc(const std::string& args) {
  const std::string dir = tempDir();
  const std::string cmd = kSim + " " + args + " >" + dir + "/out 2>" + dir + "/err </dev/null";
  const int status = std::system(cmd.c_str());
  Outcome r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readAll(dir + "/out");
  r.err = readAll(dir + "/err");
  std::system(("rm -rf " + dir).c_str());
  return r;
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

bool built() {
  if (access(kSim.c_str(), X_OK) == 0) return true;
  ADD_FAILURE() << kSim << " is not built (make all)";
  return false;
}

TEST(SimBinary, DumpSceneIsAValidSceneThatReadsBackToTheSameBytes) {
  if (!built()) return;
  const Outcome dump = vgfc("--dump-scene");
  ASSERT_EQ(dump.code, 0) << dump.err;
  const nlohmann::json j = nlohmann::json::parse(dump.out);
  EXPECT_EQ(j["rig"]["K1"][0][0], 816.5573);
  EXPECT_EQ(j["contact"]["stiffness_n_per_m"], 400.0);
  EXPECT_EQ(j["controller"]["force_ref_n"], 2.0);
  EXPECT_EQ(j["target"]["mounted"], false);
  const std::string dir = tempDir();
  write(dir + "/scene.json", dump.out);
  const Outcome again = vgfc("--scene " + dir + "/scene.json --dump-scene");
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, dump.out);
  // --seed and --mission calibrate are part of the effective scene.
  const nlohmann::json c = nlohmann::json::parse(vgfc("--mission calibrate --seed 9 --dump-scene").out);
  EXPECT_EQ(c["target"]["mounted"], true);
  EXPECT_EQ(c["seed"], 9);
}

TEST(SimBinary, BadSceneExitsTwoNamingTheFileAndTheKey) {
  if (!built()) return;
  const std::string dir = tempDir();
  write(dir + "/a.json", R"({"board": {"dots_xy_m": [[0.96, 0.0], [1.0, "y"]]}})");
  write(dir + "/b.json", R"({"controller": {"rate_hz": 5000}})");
  write(dir + "/c.json", R"({"faults": [{"kind": "heartbeat_lost", "t_s": 1}]} trailing)");
  const struct {
    std::string file, says;
  } cases[] = {{"a.json", "a.json: board.dots_xy_m[1][1]: expected a number"},
               {"b.json", "b.json: controller.rate_hz: expected an integer in [1, 1000]"},
               {"c.json", "c.json: invalid JSON"},
               {"missing.json", "missing.json"}};
  for (const auto& c : cases) {
    for (const std::string extra : {"", " --dump-scene"}) {
      const Outcome r = vgfc("--scene " + dir + "/" + c.file + extra);
      EXPECT_EQ(r.code, 2) << c.file << extra;
      EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    }
  }
}

nlohmann::json summaryOf(const std::string& dir) { return nlohmann::json::parse(readAll(dir + "/summary.json")); }

TEST(SimBinary, ControllerSectionSetsTheRateAndTheForceReference) {
  if (!built()) return;
  const std::string dir = tempDir();
  write(dir + "/s.json", R"({"name": "slow", "seed": 4, "controller": {"rate_hz": 15, "force_ref_n": 3.5}})");
  const Outcome r = vgfc("--scene " + dir + "/s.json --out " + dir + "/run --mission hold --param MIS_HOLD_S=1 --quiet");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json s = summaryOf(dir + "/run");
  EXPECT_NEAR(s["loop"]["rate_hz"].get<double>(), 15.0, 1e-6);
  EXPECT_EQ(s["scene"], "slow");
  EXPECT_EQ(s["seed"], 4);
  EXPECT_EQ(s["draw"]["force_ref_n"], 3.5);
  EXPECT_TRUE(s["fault"].is_null()) << s["fault"];  // no heartbeat or watchdog trouble at 15 Hz
  EXPECT_EQ(s["plane"]["truth"][2], 1.237);
  EXPECT_EQ(s["board_image"], "board.pgm");
  EXPECT_EQ(readAll(dir + "/run/board.pgm").substr(0, 2), "P5");
}

TEST(SimBinary, SameSceneAndSeedGiveByteIdenticalTelemetry) {
  if (!built()) return;
  std::string csv[3];
  for (int i = 0; i < 3; ++i) {
    const std::string dir = tempDir();
    const Outcome r = vgfc("--out " + dir + " --mission hold --param MIS_HOLD_S=2 --quiet --seed " + (i < 2 ? "5" : "6"));
    ASSERT_EQ(r.code, 0) << r.err;
    csv[i] = readAll(dir + "/telemetry.csv");
  }
  EXPECT_GT(csv[0].size(), 50000u);
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_NE(csv[0], csv[2]);
}

TEST(SimBinary, NothingIsAllocatedAfterTheSealHoweverLongItRuns) {
  if (!built()) return;
  for (const char* hold : {"1", "12"}) {
    const std::string dir = tempDir();
    const Outcome r = vgfc(std::string("--out ") + dir + " --quiet --mission hold --param MIS_HOLD_S=" + hold);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(summaryOf(dir)["loop"]["heap_allocs_after_seal"], 0) << "hold " << hold << " s";
  }
}

// A calibration that parses but is degenerate (the cameras 0 m apart, a 1e300 m translation, a
// number beyond double range) or belongs to cameras of another size is refused at load, exit 2
// naming the file and the key: with floating-point traps on it must never reach the loop.
TEST(SimBinary, DegenerateOrForeignCalibrationsExitTwoUnderTrapFp) {
  if (!built()) return;
  const nlohmann::json good = nlohmann::json::parse(readAll("tests/scenes/calib_thesis.json"));
  const nlohmann::json identity = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  struct Case {
    std::function<void(nlohmann::json*)> spoil;
    std::string says;
  } cases[] = {
      {[&](nlohmann::json* c) { (*c)["T_c1_c2"] = identity; }, "T_c1_c2: the cameras are 0 m apart"},
      {[](nlohmann::json* c) { (*c)["T_c1_c2"][0][3] = 1e300; }, "T_c1_c2: a translation of 1e+300 m"},
      {[](nlohmann::json* c) { (*c)["image_size"] = {640, 480}; },
       "image_size 640 x 480 does not match the cameras' 320 x 240"},
  };
  const std::string dir = tempDir();
  for (const Case& k : cases) {
    nlohmann::json c = good;
    k.spoil(&c);
    write(dir + "/calib.json", c.dump());
    // --force: each refusal leaves its summary.json in the run directory.
    const Outcome r = vgfc("--mission draw --trap-fp --quiet --calib " + dir + "/calib.json --force --out " + dir + "/run");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(dir + "/calib.json"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(k.says), std::string::npos) << r.err << "\nwanted: " << k.says;
  }
  // A number beyond double range, typed into the file.
  std::string text = good.dump();
  const std::size_t at = text.find("\"rms_px\":") + 9;
  text = text.substr(0, at) + "1e400" + text.substr(text.find_first_of(",}", at));
  write(dir + "/calib.json", text);
  const Outcome r = vgfc("--mission draw --trap-fp --quiet --calib " + dir + "/calib.json --force --out " + dir + "/run");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("rms_px"), std::string::npos) << r.err;
}

TEST(SimBinary, FaultScenesEndTheRunWithTheirFault) {
  if (!built()) return;
  const struct {
    const char* scene;
    const char* kind;
    int code;
  } cases[] = {{"fault_heartbeat", "heartbeat_lost", 1},      {"fault_drive", "drive_emergency", 1},
               {"fault_can_frames", "drive_emergency", 1},     {"fault_force_spike", "force_limit", 4},
               {"fault_wrench_nan", "force_sensor", 1},        {"fault_jr3_frozen", "force_sensor", 1}};
  for (const auto& c : cases) {
    const std::string dir = tempDir();
    const Outcome r = vgfc(std::string("--scene tests/scenes/") + c.scene + ".json --out " + dir +
                           " --quiet --trap-fp --mission hold --param MIS_HOLD_S=3");
    EXPECT_EQ(r.code, c.code) << c.scene << ": " << r.err;
    const nlohmann::json s = summaryOf(dir);
    ASSERT_TRUE(s["fault"].is_object()) << c.scene;
    EXPECT_EQ(s["fault"]["kind"], c.kind) << c.scene;
    EXPECT_EQ(s["scene"], c.scene);
    const double t = s["fault"]["t_s"].get<double>();
    EXPECT_GT(t, 1.49) << c.scene;
    EXPECT_LT(t, 1.6) << c.scene;
  }
  // A stalled controller (with the relay working, and stuck): the drives stop on their own in
  // tens of milliseconds, the loop learns it when it wakes (the stall's end, 2.0 s).
  for (const char* scene : {"fault_controller_stall", "fault_relay_stuck"}) {
    const std::string dir = tempDir();
    const Outcome r = vgfc(std::string("--scene tests/scenes/") + scene + ".json --out " + dir + " --quiet --mission hold --param MIS_HOLD_S=3");
    EXPECT_EQ(r.code, 1) << scene << ": " << r.err;
    const nlohmann::json s = summaryOf(dir);
    ASSERT_TRUE(s["fault"].is_object()) << scene;
    EXPECT_EQ(s["fault"]["kind"], "drive_lost_controller") << scene;
    EXPECT_NEAR(s["fault"]["t_s"].get<double>(), 2.0, 0.005) << scene;
    ASSERT_TRUE(s["drives"]["quick_stop_after_s"].is_number()) << scene;
    EXPECT_LE(s["drives"]["quick_stop_after_s"].get<double>(), 0.031) << scene;
  }
  // Drives with every quirk enable and hold.
  {
    const Outcome r = vgfc("--scene tests/scenes/drive_quirks.json --quiet --mission hold --param MIS_HOLD_S=1");
    EXPECT_EQ(r.code, 0) << r.err;
  }
  // The camera faults only matter to a mission that watches the cameras (tests/unit/
  // test_sim_faults.cpp); here they must parse and run.
  for (const char* scene : {"fault_camera_drop", "fault_camera_occlusion"}) {
    const Outcome r = vgfc(std::string("--scene tests/scenes/") + scene + ".json --quiet --trap-fp --mission hold --param MIS_HOLD_S=1");
    EXPECT_EQ(r.code, 0) << scene << ": " << r.err;
  }
}

}  // namespace
