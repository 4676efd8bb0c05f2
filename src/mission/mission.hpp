// The hook between the loop and the control mission (grasp, draw, calibrate): the mission is a
// step function in libfranka's shape. Each tick the loop gives it the tick's inputs (joint
// state, wrench, any new camera frames with their timestamps) and takes back the joint
// set-point; everything it returns passes the safety supervisor before the drives see it.
// step() runs after the heap seal: no allocation, no blocking, bounded work, no NaN (a NaN is
// caught, but it stops the robot). init() and summarize() run before and after the loop and
// may allocate.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "console/backend.hpp"
#include "hal/hal.hpp"
#include "robot/irb2000.hpp"
#include "base/params.hpp"
#include "telemetry/record.hpp"

namespace vgfc::mission {

struct TickInputs {
  hal::TimeNs t_ns = 0;
  double t_s = 0.0;          // since the loop started
  double dt_s = 0.004;       // the tick period
  std::uint64_t tick = 0;
  const hal::JointState* joints = nullptr;
  hal::ForceStatus force_status = hal::ForceStatus::kOk;
  const hal::WrenchSample* wrench = nullptr;
  // A camera's frame when a new one arrived this tick, else null (valid during step() only).
  std::array<const hal::Frame*, hal::kCameraCount> frames{};
  const Joints* q_cmd_prev = nullptr;  // the set-point sent last tick
};

enum class MissionState : std::uint8_t { kRunning, kDone, kFailed };

struct MissionOutput {
  Joints q_cmd_rad = Joints::Zero();  // the joint set-point for this tick
  bool gripper_closed = false;
  MissionState state = MissionState::kRunning;
  const char* phase = "";             // a static name of the mission's phase ("approach", ...)
  char failure[96] = {};              // why, when kFailed
  std::array<double, telemetry::kMissionChannels> channels{};  // telemetry, named by channelNames()
};

// What the console's features and plane commands show.
struct MissionReport {
  StaticVector<console::FeatureEntry, console::kMaxFeatures> features;
  bool plane_valid = false;
  std::array<double, 3> plane{};  // p1, p2, p4
};

struct MissionContext {
  ParamTable* params = nullptr;
  const Irb2000* robot = nullptr;
  const JointLimits* limits = nullptr;
  double rate_hz = 250.0;
  // The contact force the draw mission regulates to (N); the sim board sets it from the scene's
  // controller.force_ref_n (and the firmware then sets the parameter FORCE_REF_N, when a
  // mission registered it, to the same value).
  double force_ref_n = 2.0;
  // The drawing servo's degrees of freedom (3 or 6), from the scene's controller.draw_dof on
  // the sim board (the firmware sets the parameter DRAW_6DOF from it); 0: the parameter's own
  // value (its default, or the board file's params).
  int draw_dof = 0;
  // The draw mission's law in contact (0 direct, 1 impedance: force::ForceMode); the sim board
  // sets it from controller.force_mode, the firmware the parameter FORCE_MODE from it; -1: the
  // parameter's own value (its default, or the board file's params).
  int force_mode = -1;
  std::uint64_t seed = 1;
  std::string scene_name;  // the scene's name for summary.json (empty: the board's name)
  // The cameras' image size (px): the board file's cameras, the scene's rig on the sim board.
  // A calibration of another size belongs to other cameras. 0: not known.
  int image_width = 0, image_height = 0;
  double camera_fps = 0.0;  // their nominal frame rate (the rate of new features); 0: not known
  std::string calib_path;
  std::string scene_path;
  std::string out_dir;
};

class Mission {
 public:
  virtual ~Mission() = default;
  virtual const char* name() const = 0;
  // Init only: parameters, files. Returns false with a message (exit code 2).
  virtual bool init(const MissionContext& context, std::string* error) = 0;
  // The robot is enabled; the first step follows in the same tick.
  virtual void start(const TickInputs& in) = 0;
  virtual void step(const TickInputs& in, MissionOutput* out) = 0;
  // The robot is being stopped (a fault, the console): no more steps until start().
  virtual void stop() {}
  // A stop the operator asked for (a signal) while the arm is sound: a mission whose tool
  // touches something may first bring it clear (the draw mission lifts the pen off the board).
  // True if it does: the loop goes on stepping it, through the supervisor, until it reports
  // kFailed (clear) or a bound of time passes, then stops the robot (stop()). False: at once.
  virtual bool beginSafeExit(double t_s, const char* why) {
    (void)t_s;
    (void)why;
    return false;
  }
  // While true the camera watchdog runs.
  virtual bool needsCameras() const { return false; }
  virtual void report(MissionReport* out) const { *out = MissionReport{}; }
  // kMissionChannels telemetry column names with units ("err_px", ...); null entries unused.
  virtual const char* const* channelNames() const { return nullptr; }
  // After the loop: the mission's parts of summary.json (docs/mission.md: grasp, draw, plane).
  virtual void summarize(nlohmann::json* summary) const { (void)summary; }
};

}  // namespace vgfc::mission
