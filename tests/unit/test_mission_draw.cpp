// The draw mission as the firmware sees it (mission/draw/draw_mission), on scripted inputs without a
// simulated cell: its parameters and the calibration file's errors at init, its telemetry
// channels (named with units, formatted whole by the CSV writer), the park move of the acquire
// phase within the joints' speed limits, the acquire phase's timeout with no images (a clean
// failure naming the phase), the firmware's stop, and no allocation in start() and step().
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "base/heap.hpp"
#include "base/units.hpp"
#include "cell/thesis_cell.hpp"
#include "io/calib_file.hpp"
#include "mission/draw/draw_mission.hpp"
#include "telemetry/csv_writer.hpp"

using namespace vgfc;
using namespace vgfc::mission;
using namespace vgfc::mission::draw;

namespace {

struct Fixture {
  ParamTable params;
  Irb2000 robot;
  JointLimits limits = irb2000Limits();
  mission::MissionContext context;
  std::unique_ptr<DrawMission> mission = std::make_unique<DrawMission>();  // 1.5 MB: not on the stack
  hal::JointState joints;
  hal::WrenchSample wrench;
  Fixture() {
    context.params = &params;
    context.robot = &robot;
    context.limits = &limits;
    context.rate_hz = 250.0;
    // The board file's start: the tool pointing down 6 cm above the table.
    Joints q;
    q << 0.0, 3.6, -0.7, 0.0, 87.1, 0.0;
    joints.q_rad = q * kRadPerDeg;
    wrench.force_n = Vec3(0, 0, -11.8);
  }
  mission::TickInputs inputs(std::uint64_t tick) const {
    mission::TickInputs in;
    in.tick = tick;
    in.dt_s = 0.004;
    in.t_s = 0.004 * static_cast<double>(tick);
    in.t_ns = static_cast<hal::TimeNs>(tick) * 4'000'000;
    in.joints = &joints;
    in.wrench = &wrench;
    in.force_status = hal::ForceStatus::kOk;
    return in;
  }
};

}  // namespace

TEST(DrawMissionInit, RegistersItsParametersAndReadsTheCalibration) {
  Fixture f;
  std::string error;
  ASSERT_TRUE(f.mission->initWith(f.context, cell::defaultRig(), defaultDrawConfig(), &error)) << error;
  for (const ParamDef& d : kDrawParams) EXPECT_GE(f.params.find(d.name), 0) << d.name;
  EXPECT_DOUBLE_EQ(f.params.get(f.params.find("FORCE_REF_N")), 2.0);
  // A second init (the console's restart) does not register them twice.
  const int size = f.params.size();
  ASSERT_TRUE(f.mission->initWith(f.context, cell::defaultRig(), defaultDrawConfig(), &error)) << error;
  EXPECT_EQ(f.params.size(), size);
  EXPECT_STREQ(f.mission->name(), "draw");
  EXPECT_TRUE(f.mission->needsCameras());
}

TEST(DrawMissionInit, BadCalibrationFileIsNamed) {
  Fixture f;
  char path[] = "/tmp/vgfc-calib-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  const char text[] = "{ \"K1\": 3 }\n";
  ASSERT_EQ(write(fd, text, sizeof text - 1), static_cast<ssize_t>(sizeof text - 1));
  close(fd);
  f.context.calib_path = path;
  std::string error;
  EXPECT_FALSE(f.mission->init(f.context, &error));
  EXPECT_NE(error.find("--calib"), std::string::npos) << error;
  EXPECT_NE(error.find(path), std::string::npos) << error;
  f.context.calib_path = "/nonexistent/calib.json";
  EXPECT_FALSE(f.mission->init(f.context, &error));
  EXPECT_NE(error.find("/nonexistent/calib.json"), std::string::npos) << error;
  std::remove(path);
}

TEST(DrawMissionInit, ACalibrationOfAnotherModeIsRefusedByMode) {
  // A valid calib.json of a camera on the flange: the draw mission needs two fixed cameras.
  Fixture f;
  io::CalibrationFile c;
  c.mode = calib::RigMode::kEyeInHand;
  c.cameras = 1;
  c.rig = cell::defaultRig();
  const std::string path = "/tmp/vgfc-calib-eye-in-hand-" + std::to_string(getpid()) + ".json";
  io::writeCalibration(path, c);
  f.context.calib_path = path;
  std::string error;
  EXPECT_FALSE(f.mission->init(f.context, &error));
  EXPECT_NE(error.find("is a calibration of mode eye_in_hand with 1 camera"), std::string::npos) << error;
  std::remove(path.c_str());
}

TEST(DrawMissionInit, MissingContextIsRefused) {
  Fixture f;
  f.context.robot = nullptr;
  std::string error;
  EXPECT_FALSE(f.mission->initWith(f.context, cell::defaultRig(), defaultDrawConfig(), &error));
  EXPECT_FALSE(error.empty());
}

TEST(DrawMissionTelemetry, ChannelsAreNamedWithUnitsAndFitARow) {
  Fixture f;
  const char* const* names = f.mission->channelNames();
  std::set<std::string> seen;
  const std::set<std::string> unitless = {"mission_phase", "holding", "plane_p1", "plane_p2", "target_dot",
                                          "contact_phase"};
  const char* units[] = {"_px", "_m", "_m_s", "_rad_s", "_n", "_rad", "_deg", "_mm"};
  for (int i = 0; i < kChannelCount; ++i) {
    ASSERT_NE(names[i], nullptr) << i;
    const std::string n = names[i];
    EXPECT_TRUE(seen.insert(n).second) << "duplicate " << n;
    bool unit = unitless.count(n) > 0;
    for (const char* u : units) unit = unit || (n.size() > std::strlen(u) && n.compare(n.size() - std::strlen(u), std::string::npos, u) == 0);
    EXPECT_TRUE(unit) << n << " has no unit";
  }
  // A record with every channel at full precision still makes a row (telemetry.csv).
  telemetry::Record r;
  for (double& v : r.mission) v = -1.2345678901234567e-123;
  for (double& v : r.q_rad) v = -3.141592653589793;
  for (double& v : r.q_cmd_rad) v = -3.141592653589793;
  for (double& v : r.qd_rad_s) v = -3.141592653589793;
  char row[4095];
  EXPECT_GT(telemetry::CsvWriter::formatRow(r, row, sizeof row), 0u);
  char header[2048];
  EXPECT_GT(telemetry::CsvWriter::formatHeader(names, header, sizeof header), 0u);
}

TEST(DrawMissionStep, ParksWithinTheSpeedLimitsThenTimesOutWithoutImages) {
  Fixture f;
  std::string error;
  DrawConfig cfg = defaultDrawConfig();
  cfg.limits.timeout_s[static_cast<int>(DrawPhase::kAcquire)] = 6.0;
  cfg.scene_timeout_s = 100.0;  // the phase's own timeout first
  ASSERT_TRUE(f.mission->initWith(f.context, cell::defaultRig(), cfg, &error)) << error;
  mission::MissionOutput out;
  std::uint64_t tick = 0;
  heap::Probe probe;
  f.mission->start(f.inputs(tick));
  Joints prev = f.joints.q_rad;
  double worst_ratio = 0.0;
  while (tick < 2500) {  // 10 s
    out = mission::MissionOutput{};
    f.mission->step(f.inputs(tick), &out);
    worst_ratio = std::max(worst_ratio, f.robot.speedRatio((out.q_cmd_rad - prev) / 0.004));
    prev = out.q_cmd_rad;
    f.joints.q_rad = out.q_cmd_rad;  // an arm that follows exactly
    ++tick;
    if (out.state != mission::MissionState::kRunning) break;
  }
  EXPECT_EQ(probe.count(), 0u) << "start() and step() allocate nothing";
  ASSERT_EQ(out.state, mission::MissionState::kFailed);
  EXPECT_STREQ(out.phase, "acquire");
  EXPECT_STREQ(out.failure, "acquire: timed out");
  EXPECT_NEAR(0.004 * static_cast<double>(tick), 6.0, 0.01);
  EXPECT_LE(worst_ratio, cfg.joint_speed_fraction + 1e-6);
  // The arm went to the park pose, pointing down.
  const Pose park = f.robot.forward(out.q_cmd_rad);
  EXPECT_LT((park.translation() - cfg.park_b).norm(), 1e-6);
  EXPECT_LT((park.rotation().col(2) - Vec3(0, 0, -1)).norm(), 1e-6);
  EXPECT_EQ(f.mission->acquirePhase().stage(), AcquirePhase::Stage::kScene);
  for (int i = 0; i < kChannelCount; ++i) EXPECT_FALSE(std::isinf(out.channels[static_cast<std::size_t>(i)])) << i;
  // Its summary keys exist even for a failed run.
  nlohmann::json s;
  f.mission->summarize(&s);
  EXPECT_TRUE(s["grasp"]["image_err_px"].is_null());
  EXPECT_DOUBLE_EQ(s["draw"]["force_ref_n"].get<double>(), 2.0);
  EXPECT_TRUE(s["plane"]["estimate"].is_null());
  EXPECT_EQ(s["mission_draw"]["failure"].get<std::string>(), "acquire: timed out");
  EXPECT_EQ(s["mission_draw"]["phases"]["acquire"]["start_s"].get<double>(), 0.0);
}

// The whole-frame search gives up scene_timeout_s after the arm settled at the park pose, and
// says that it had no frames.
TEST(DrawMissionStep, SceneSearchGivesUpAfterItsTimeoutNamingWhatItLacked) {
  Fixture f;
  std::string error;
  const DrawConfig cfg = defaultDrawConfig();
  ASSERT_TRUE(f.mission->initWith(f.context, cell::defaultRig(), cfg, &error)) << error;
  mission::MissionOutput out;
  std::uint64_t tick = 0;
  f.mission->start(f.inputs(tick));
  double scene_from_s = -1.0;
  while (tick < 2500) {
    out = mission::MissionOutput{};
    f.mission->step(f.inputs(tick), &out);
    if (scene_from_s < 0.0 && f.mission->acquirePhase().stage() == AcquirePhase::Stage::kScene) scene_from_s = 0.004 * static_cast<double>(tick);
    f.joints.q_rad = out.q_cmd_rad;
    ++tick;
    if (out.state != mission::MissionState::kRunning) break;
  }
  ASSERT_EQ(out.state, mission::MissionState::kFailed);
  EXPECT_STREQ(out.failure, "acquire: no frames from both cameras after the arm settled");
  ASSERT_GT(scene_from_s, 0.0);
  EXPECT_NEAR(0.004 * static_cast<double>(tick) - scene_from_s, cfg.scene_timeout_s, 0.01);
}

TEST(DrawMissionStep, TheFirmwaresStopEndsIt) {
  Fixture f;
  std::string error;
  ASSERT_TRUE(f.mission->initWith(f.context, cell::defaultRig(), defaultDrawConfig(), &error)) << error;
  mission::MissionOutput out;
  f.mission->start(f.inputs(0));
  for (std::uint64_t tick = 0; tick < 100; ++tick) f.mission->step(f.inputs(tick), &out);
  f.mission->stop();
  EXPECT_EQ(f.mission->machine().state(), MachineState::kFailed);
  nlohmann::json s;
  f.mission->summarize(&s);
  EXPECT_TRUE(s["mission_draw"]["stopped_by_firmware"].get<bool>());
  // A restart runs again from acquire.
  f.mission->start(f.inputs(200));
  EXPECT_EQ(f.mission->machine().state(), MachineState::kRunning);
  EXPECT_EQ(f.mission->machine().phase(), DrawPhase::kAcquire);
}

TEST(DrawMissionStep, NonFiniteJointsNeverReachTheSetPoint) {
  Fixture f;
  std::string error;
  ASSERT_TRUE(f.mission->initWith(f.context, cell::defaultRig(), defaultDrawConfig(), &error)) << error;
  mission::MissionOutput out;
  f.mission->start(f.inputs(0));
  f.mission->step(f.inputs(1), &out);
  f.joints.q_rad[2] = std::nan("");
  for (std::uint64_t tick = 2; tick < 50; ++tick) {
    f.mission->step(f.inputs(tick), &out);
    EXPECT_TRUE(out.q_cmd_rad.allFinite());
  }
}
