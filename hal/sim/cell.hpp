// The simulated thesis cell: the world that the sim board's clock advances between two control
// ticks (lockstep, docs/architecture.md). It owns the physics and the truth; the controller sees it only
// through the protocol-level devices it drives:
//   - the arm (arm.hpp): six CiA 402 drives on the in-process CAN bus following their cyclic
//     set-points through the lag of (2.45), speed-limited, encoder-quantised; T_b_g by the
//     IRB 2000 kinematics;
//   - the gripper: closing it near the pen attaches the pen with the actual relative pose (a
//     misaligned grasp shows up as an offset tip); opening releases it (into the holder when it
//     is above it, else straight down onto what is below);
//   - the contact of the pen tip with the board (contact.hpp: the spring of 2.46, friction with
//     stick-slip) and the ink it lays while it presses;
//   - the JR3 (force_sensor_model.hpp): contact, tool weight and faults in sensor axes (the
//     flange frame, axes parallel to g), the DSP's filter cascade at 8 kHz, bias and noise,
//     served as counts of every filter channel through the fake JR3 device;
//   - two cameras (sim_camera.hpp) rendering the cell (render.hpp) at their own capture times
//     (a phase offset per camera, 30 fps), delivered after their transfer latency as UYVY.
// The physics runs in substeps of 1/8000 s (the JR3 DSP rate). Deterministic for a scene and
// seed. Construction allocates; advanceTo() and setPhase() never do.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "cell/thesis_cell.hpp"
#include "hal/null/null_hal.hpp"
#include "hal/jr3/fake_jr3.hpp"
#include "hal/null/stepped_clock.hpp"
#include "hal/sim/arm.hpp"
#include "hal/sim/contact.hpp"
#include "hal/sim/force_sensor_model.hpp"
#include "hal/sim/relay.hpp"
#include "hal/sim/render.hpp"
#include "hal/sim/scene.hpp"
#include "hal/sim/sim_camera.hpp"
#include "hal/socketcan/inproc_bus.hpp"

namespace vgfc::sim {

// The board's lockstep clock (hal/null SteppedClock), which also shows the world's time while
// the world advances: the drives' heartbeats and the bus' frame stamps fall at their true
// times between two ticks, as on a real bus (a 15 Hz loop reads 66 ms of traffic at once).
// A controller stall (scene fault controller_stall) is a sleep that wakes late: the sleep that
// crosses the stall's start returns only at its end, the world and the drives going on in
// between, as for a hung process.
class CellClock : public hal::SteppedClock {
 public:
  hal::TimeNs now() override { return inside_ ? inner_ns_ : SteppedClock::now(); }
  void sleepUntil(hal::TimeNs deadline_ns) override;
  void enterStep(hal::TimeNs t_ns) {
    inner_ns_ = t_ns;
    inside_ = true;
  }
  void leaveStep() { inside_ = false; }
  // Init only.
  void addStall(hal::TimeNs from_ns, hal::TimeNs duration_ns) { stalls_.push_back({from_ns, duration_ns, false}); }

 private:
  struct Stall {
    hal::TimeNs from_ns, duration_ns;
    bool done;
  };
  hal::TimeNs inner_ns_ = 0;
  bool inside_ = false;
  std::vector<Stall> stalls_;
};

// The devices the world drives; the board owns them.
struct CellDevices {
  CellClock* clock = nullptr;
  hal::InprocBus* bus = nullptr;
  std::array<hal::FakeCia402Drive*, 6> drives{};
  hal::FakeJr3Device* jr3 = nullptr;
  std::array<SimCamera*, 2> cameras{};
  const hal::NullGripper* gripper = nullptr;  // the valve's state; the cell catches the pen
  SimRelay* relay = nullptr;  // the e-stop line's relay: its contacts power the drives
};

enum class PenState : std::uint8_t { kInHolder, kInGripper, kLoose };

// What the truth-based summary is computed from (truth.hpp).
struct TruthLog {
  // The grasp: the gripper's pose in the holder's frame and the pen's pose in the gripper when
  // the gripper closed on the pen (the first time).
  bool grasped = false;
  double grasp_t_s = 0.0;
  Pose T_o_g = Pose::Identity();
  Pose T_g_p = Pose::Identity();
  // The "draw" phase: the true contact force integrated over time.
  double draw_s = 0.0;
  double draw_f_dt = 0.0;
  double draw_f2_dt = 0.0;
  double draw_f_max = 0.0;
  double draw_lost_s = 0.0;   // in "draw" without contact
  // The angle between the true pen's axis and the true board's normal, in "draw" in contact.
  double draw_axis_s = 0.0, draw_axis2_dt = 0.0, draw_axis_max_rad = 0.0;
  double draw_start_s = -1.0;
  double draw_end_s = -1.0;
  // Where the tip touched the board (base X, Y), every 0.5 mm along its path while it pressed.
  std::vector<Vec2> trace;    // capacity reserved at init
  std::size_t trace_count = 0;
  bool trace_full = false;
  // The arm model's error as the board sees it: over the substeps in contact, the sum of how
  // far the board's plane through the model's tip (the nominal kinematics at the encoders'
  // joints, with the pen where it truly sits in the gripper) lies above the true one (m).
  double model_offset_sum_m = 0.0;
  std::size_t model_offset_count = 0;
  // The true contact force over the whole run, every kForceTraceStep substeps (2 ms), in the
  // firmware's clock: t_s from the loop's first tick (the first setPhase call).
  struct ForceSample {
    float t_s;
    float force_n;
  };
  static constexpr int kForceTraceStep = 16;
  std::vector<ForceSample> force_trace;  // capacity reserved at init
  std::size_t force_count = 0;
  bool force_full = false;
  double first_tick_s = -1.0;            // sim time of the loop's first tick
  // The peak true contact force of the whole run.
  double max_force_n = 0.0;
  // The first time the master fell silent (more than 1.5 ticks without a frame) with a drive
  // enabled: when its last frame went out, when every drive had left operation enabled (quick
  // stop, disabled, fault; -1: not while it was silent), and the largest joint speed from its
  // last frame until it spoke again.
  bool silence_seen = false;
  double silence_last_frame_s = -1.0;
  double silence_all_stopped_s = -1.0;
  double silence_max_speed_rad_s = 0.0;
};

class SimCell : public hal::World {
 public:
  static constexpr double kSubstep_s = 1.0 / 8000.0;

  // Init: builds the rendered scene, the renderers and the ink raster. q0 are the serial joint
  // angles the arm starts at.
  SimCell(const CellScene& scene, const ArmConfig& arm, const Joints& q0_rad, const CellDevices& devices,
          std::uint64_t seed);
  ~SimCell() override;
  SimCell(const SimCell&) = delete;
  SimCell& operator=(const SimCell&) = delete;

  void advanceTo(hal::TimeNs t_ns) override;
  // The mission's phase this tick (a static string; "" when no mission runs).
  void setPhase(const char* phase);

  // Truth, for the summary and the tests.
  const CellScene& scene() const { return scene_; }
  hal::TimeNs time() const { return t_ns_; }
  const SimArm& arm() const { return arm_; }
  Pose toolPose() const { return arm_.toolPose(); }
  PenState penState() const { return pen_state_; }
  const Pose& penPose() const { return T_b_p_; }   // frame p: origin at the tip, z_p to the cap
  const Pose& holderPose() const { return T_b_o_; }
  const BoardContact& contact() const { return contact_; }
  double contactForce() const { return in_contact_ ? contact_.normalForce() : 0.0; }
  bool inContact() const { return in_contact_; }
  // The load on the sensor (sensor axes), before the DSP filters and the noise.
  const Vec3& sensorForce() const { return load_force_s_; }
  const InkRaster& ink() const { return ink_; }
  const TruthLog& truth() const { return truth_; }
  // The board patch's frame w (origin at the board's centre on the plane, z the up normal).
  const Pose& boardFrame() const { return T_b_w_; }
  // The base X, Y of board coordinates and back.
  Vec2 boardToBase(const Vec2& uv) const;
  Vec2 baseToBoard(const Vec2& xy) const;
  const Scene& renderScene() const { return render_scene_; }
  // Renders what camera k sees now (noise from `seed`), for tests.
  void renderNow(int k, std::uint64_t seed, MutableGrayView out);

 private:
  void buildScene();
  double penLength() const { return cell::kPenLength_m + scene_.pen_length_error_m; }
  void applyInstantFaults(double t_s);
  void updateGripper();
  void substep(double t_s, double h);
  void stampInk(const Vec3& tip_b);
  void captureFrames(hal::TimeNs t_ns);
  void poseBodies();
  void serveWrench(double t_s, int samples);
  void watchSilence(double t_s);
  bool windowActive(FaultKind kind, double t_s, int camera = 0, const FaultSpec** which = nullptr) const;

  CellScene scene_;
  CellDevices dev_;
  std::uint64_t seed_;
  SimArm arm_;
  BoardContact contact_;
  ForceSensorModel force_model_;
  ForceSensorModel torque_model_;
  GaussianNoise noise_;

  hal::TimeNs t_ns_ = 0;
  bool started_ = false;
  const char* phase_ = "";
  bool drawing_ = false;

  // The pen and the gripper.
  PenState pen_state_ = PenState::kInHolder;
  Pose T_b_o_;
  Pose T_b_p_;
  Pose T_g_p_;
  bool gripper_closed_ = false;
  Vec3 tip_prev_b_ = Vec3::Zero();
  bool in_contact_ = false;
  Vec3 load_force_s_ = Vec3::Zero();
  Vec3 load_torque_s_ = Vec3::Zero();

  // Faults already applied (instant kinds), one flag per scene fault.
  std::vector<std::uint8_t> fault_done_;

  // Rendering.
  Scene render_scene_;
  int pen_body_ = -1, gripper_body_ = -1;
  int finger_first_[2] = {-1, -1};
  int target_patch_ = -1;
  Pose T_b_w_;
  InkRaster ink_;
  Vec2 last_stamp_uv_ = Vec2::Zero();
  bool stamped_ = false;
  Vec2 last_trace_xy_ = Vec2::Zero();
  int force_trace_phase_ = 0;
  hal::TimeNs seen_master_frame_ns_ = -1;
  double speed_since_frame_ = 0.0;
  bool silent_ = false;
  std::array<std::unique_ptr<Renderer>, 2> renderers_;
  std::array<std::uint64_t, 2> next_frame_{};   // index of each camera's next capture
  std::array<hal::TimeNs, 2> period_ns_{};
  std::array<hal::TimeNs, 2> phase_ns_{};
  std::array<hal::TimeNs, 2> latency_ns_{};
  std::array<SensorModel, 2> sensor_;  // per camera: exposure, vignetting, defocus
  TruthLog truth_;
};

}  // namespace vgfc::sim
