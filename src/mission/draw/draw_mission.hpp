// The draw mission (thesis chapter 3, docs/mission.md): the robot grasps the pen standing in
// its holder by stereo visual servoing, then draws lines between the dots on the whiteboard at
// a constant contact force while it estimates the board's plane. DrawMission is the
// coordinator: it runs the phase machine (mission/phases) and, each tick, the current phase's
// step on the mission's parts.
//   phases    acquire_phase   park, survey the scene, move above the holder, find the gripper's dots
//             grasp_phase     the 4-DOF servo to the pre-grasp and the grasp; close the gripper
//             line_phase      lift, retract, home: one straight move each
//             transfer_phase  the band found, its servo to above the first dot
//             contact_phase   approach: tare, down to contact; draw: dot to dot at a constant force
//   parts     scene_survey    the holder, the board's dots, their order, the plane's prior, y_r of the grasp
//             feature_tracks  the gripper's dots and the band tracked in both cameras, found again when lost
//             camera_frames   each camera's latest frame
//             tool_view       the gripper's dots and the band as the calibrated cameras see them
//             arm_motion      the joint set-point (2.26-2.31) and the gripper
//             records         what summary.json gets (draw_summary.cpp writes it)
// Every phase has a timeout and a safe exit; a lost feature holds the robot (in contact the
// force control goes on) while the tracks look for it, and gives up after a timeout.
//
// init() reads the calibration (--calib, io/calib_file) and registers the parameters; start()
// and step() run after the heap seal and allocate nothing; summarize() writes the mission's
// keys of summary.json (docs/mission.md: grasp.image_err_px, grasp.time_s, draw.force_ref_n,
// draw.time_s, plane.estimate, plane.converged_s, and a "mission_draw" section).
#pragma once

#include <string>

#include "camera/stereo.hpp"
#include "mission/draw/acquire_phase.hpp"
#include "mission/draw/arm_motion.hpp"
#include "mission/draw/camera_frames.hpp"
#include "mission/draw/contact_phase.hpp"
#include "mission/draw/draw_config.hpp"
#include "mission/draw/feature_tracks.hpp"
#include "mission/draw/grasp_phase.hpp"
#include "mission/draw/line_phase.hpp"
#include "mission/draw/phase_context.hpp"
#include "mission/draw/phases.hpp"
#include "mission/draw/records.hpp"
#include "mission/draw/scene_survey.hpp"
#include "mission/draw/tool_view.hpp"
#include "mission/draw/transfer_phase.hpp"
#include "mission/mission.hpp"

namespace vgfc::mission::draw {

// The telemetry channels (channelNames(): names with units). Features: the gripper's dots 0-3
// while grasping, the tip mark as feature 0 from the transfer on; the reference of feature 0;
// the gripper's dots as the tracker measured them in each frame (before the Kalman filter).
enum Channel : int {
  kChPhase = 0,        // DrawPhase index ("mission_phase")
  kChHolding = 1,      // 1 while a lost feature holds the robot
  kChCam1 = 2,         // u, v of features 0-3 in camera 1 (px)
  kChCam2 = 10,        // ... in camera 2
  kChRef = 18,         // feature 0's reference: u1, v1, u2, v2 (px)
  kChImageError = 22,  // mean |y_r - y| of the servoed features (px)
  kChScrew = 23,       // the screw sent: vx, vy, vz (m/s), wz (rad/s)
  kChForce = 27,       // the tared, filtered contact force F (N)
  kChForceRef = 28,    // F_r (N)
  kChPlane = 29,       // the plane estimate p1, p2, p4 (-, -, m)
  kChTarget = 32,      // the dot being drawn to (index into the found dots)
  kChContact = 33,     // force::ContactPhase index
  kChTool = 34,        // tool centre point x, y, z (m) and yaw (rad), measured
  kChSlopeSigma = 38,  // the plane estimate's slope sigma (deg)
  kChHeightSigma = 39, // its height sigma at the dots' centre (mm)
  kChMeasured1 = 40,   // u, v of the gripper's dots 0-3 as measured in camera 1's frame of the tick
  kChMeasured2 = 48,   // ... in camera 2's (NaN: no frame this tick, not tracked, or missed in it)
  kChannelCount = 56,
};
static_assert(kChannelCount <= telemetry::kMissionChannels, "the draw mission's channels fit the record");

class DrawMission : public Mission {
 public:
  DrawMission();
  const char* name() const override { return "draw"; }
  bool init(const MissionContext& context, std::string* error) override;
  void start(const TickInputs& in) override;
  void step(const TickInputs& in, MissionOutput* out) override;
  void stop() override;
  // With the pen on or near the board (approach, draw): the phases' own safe exit, the retract.
  bool beginSafeExit(double t_s, const char* why) override;
  bool needsCameras() const override { return true; }
  void report(MissionReport* out) const override;
  const char* const* channelNames() const override;
  void summarize(nlohmann::json* summary) const override;

  // For tests: init with a rig and settings instead of files and parameters.
  bool initWith(const MissionContext& context, const StereoRig& rig, const DrawConfig& config,
                std::string* error);
  const PhaseMachine& machine() const { return machine_; }
  const DrawConfig& config() const { return cfg_; }
  const Scene& scene() const { return survey_.scene(); }
  const AcquirePhase& acquirePhase() const { return acquire_; }
  const AcquireView& acquireView() const { return records_.acquire_view; }

 private:
  DrawContext context(double t_s);
  void beginPhase(DrawPhase p, DrawContext& c);
  void stepPhase(DrawPhase p, DrawContext& c, const TickInputs& in);
  // Begins the machine's phase if it changed since the last call.
  void syncPhase(double t_s);
  void writeChannels(MissionOutput* out) const;

  // Configuration (init).
  DrawConfig cfg_;
  double rate_hz_ = 0.0;  // the loop's rate the mission was set up for
  StereoRig rig_;
  std::string calib_source_ = "none";
  DrawParams params_;
  ToolView tool_;

  // The parts.
  PhaseMachine machine_;
  std::uint32_t seen_changes_ = 0;
  ArmMotion arm_;
  CameraFrames frames_;
  FeatureTracks tracks_;
  SceneSurvey survey_;
  ContactControl contact_;
  DrawRecords records_;
  ServoView view_;
  double t_s_ = 0.0;
  bool stopped_ = false;  // by the firmware
  std::string out_dir_;   // the run directory: the acquisition's overlays (summarize)

  // The phases.
  AcquirePhase acquire_;
  GraspPhase grasp_;
  LinePhase lift_{LinePhase::Kind::kLift};
  TransferPhase transfer_;
  ApproachPhase approach_;
  DrawingPhase drawing_;
  LinePhase retract_{LinePhase::Kind::kRetract};
  LinePhase home_{LinePhase::Kind::kHome};
};

}  // namespace vgfc::mission::draw
