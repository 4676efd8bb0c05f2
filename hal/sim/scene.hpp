// The scene file of the simulated cell (docs/simulator.md): what the world is made of and how it
// misbehaves. Every key is optional; the defaults are the thesis cell of cell/thesis_cell.hpp
// (rig, gripper, holder, pen, board plane, calibration target) plus the layout of the work
// area chosen here (where the holder and the board stand, the user's dots). Unknown keys,
// wrong types and out-of-range values are errors that name the key (exit 2); sceneToJson()
// writes every value back, and its output is a valid scene file that parses to the same scene
// (--dump-scene). Init-time code: parsing and printing allocate.
//
// Keys (units in the names; angles in degrees, as in every file a person edits):
//   name, seed
//   rig:     K1, K2 (3x3), dist1, dist2 ([k1, k2]), T_c1_b, T_c1_c2 (4x4), width, height, fps,
//            pixel_noise, phase_ms [2], latency_ms [2], exposure_gain [2], vignetting [2],
//            blur_px [2] (each camera's sensor and lens: render.hpp SensorModel)
//   pen:     xy_m [2], yaw_deg, grasp_offset_m [3] (a misplacement of the pen in its holder),
//            length_error_m, width_error_m (the true pen against cell::kPenLength_m, kPenWidth_m)
//   board:   plane [p1, p2, p4], centre_xy_m [2], size_m [2], dots_xy_m [[x, y], ...],
//            dot_radius_m, ink_radius_m, dot_grey, grey (reflectances)
//   contact: stiffness_n_per_m, lateral_stiffness_n_per_m, mu, mu_static, stick_speed_m_s
//   force_sensor: noise_n, noise_nm, bias_n [3], tool_mass_kg
//   robot:   lag_s (T_rob of 2.45), joint_offset_deg [6] (the true joint zeros: the encoders
//            read q_true - offset), link_error_m {d1_m, a1_m, a2_m, a3_m, d4_m, d6_m, tool_m [3]}
//            (the true arm against the model of docs/robot.md), encoder_noise_counts
//   target:  mounted, inner_corners [cols, rows], square_m, border_m, T_g_t (4x4)
//   controller: rate_hz, force_ref_n, draw_dof (3 | 6), force_mode
//   drives:  quirks [names]: sdo_no_size, fixed_pdo_mapping, tpdo_no_rtr_required (every drive
//            behaves so; hal/socketcan/fake_drive.hpp)
//   faults:  [{kind, ...}] with kind one of camera_drop, camera_occlusion (camera, from_s, to_s,
//            rect_px for an occlusion), force_spike (from_s, to_s, force_n [3]), wrench_nan
//            (from_s, to_s), can_lost_frames (t_s, count), drive_fault (t_s, joint, emcy_code),
//            heartbeat_lost (t_s, joint), controller_stall (t_s, duration_s), jr3_frozen
//            (from_s, to_s), relay_stuck (t_s). Times are simulated seconds from boot.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "base/named_enum.hpp"
#include "camera/stereo.hpp"
#include "force/plane.hpp"
#include "hal/socketcan/fake_drive.hpp"
#include "math/types.hpp"
#include "robot/irb2000.hpp"

namespace vgfc::sim {

#define VGFC_SIM_FAULT_KIND(X)                                                                                              \
  X(kCameraDrop, "camera_drop") /* the camera delivers no frame in [from, to) (its sequence skips) */                       \
  X(kCameraOcclusion, "camera_occlusion") /* a grey object hides rect_px of its frames in [from, to) */                     \
  X(kForceSpike, "force_spike") /* force_n (sensor axes) added to the load in [from, to) */                                 \
  X(kWrenchNan, "wrench_nan") /* the sensor's value is not a number in [from, to) */                                        \
  X(kCanLostFrames, "can_lost_frames") /* the next `count` frames the master sends after t are lost */                      \
  X(kDriveFault, "drive_fault") /* drive `joint` enters its fault state at t with EMCY emcy_code */                         \
  X(kHeartbeatLost, "heartbeat_lost") /* drive `joint` stops its heartbeat at t */                                          \
  X(kControllerStall, "controller_stall") /* the loop sends nothing for duration_s from t (hung); world and drives go on */ \
  X(kJr3Frozen, "jr3_frozen") /* the JR3 DSP stops in [from, to): counter and registers stand */                            \
  X(kRelayStuck, "relay_stuck") /* from t the safety relay's contacts stay closed whatever its input does */
VGFC_NAMED_ENUM(FaultKind, std::uint8_t, VGFC_SIM_FAULT_KIND)

struct FaultSpec {
  FaultKind kind = FaultKind::kCameraDrop;
  int camera = 1;           // 1 or 2
  double from_s = 0.0;      // window faults
  double to_s = 0.0;
  double t_s = 0.0;         // instant faults
  std::array<int, 4> rect_px{0, 0, 0, 0};  // x0, y0, x1, y1 (exclusive)
  Vec3 force_n = Vec3::Zero();
  int count = 1;
  int joint = 1;            // 1..6
  int emcy_code = 0x7300;   // CiA 301 error code (0x7300: sensor)
  double duration_s = 0.0;  // controller_stall
};

// The true arm's kinematic parameters minus the model's (robot/irb2000.hpp Irb2000Geometry,
// docs/robot.md): the link lengths and offsets, and the tool centre point in the flange frame.
struct LinkErrors {
  double d1_m = 0.0, a1_m = 0.0, a2_m = 0.0, a3_m = 0.0, d4_m = 0.0, d6_m = 0.0;
  Vec3 tool_m = Vec3::Zero();
};
// The nominal geometry with the errors added.
Irb2000Geometry trueGeometry(const LinkErrors& e, const Irb2000Geometry& nominal = {});

struct CellScene {
  std::string name = "thesis";
  std::uint64_t seed = 1;

  StereoRig rig;                               // K, distortion, T_c1_b, T_c1_c2, size
  double fps = 30.0;
  double pixel_noise = 2.0;                    // grey levels (standard deviation)
  std::array<double, 2> phase_s{0.0, 0.011};   // first exposure of each camera after t = 0
  std::array<double, 2> latency_s{0.025, 0.028};  // capture to delivery
  std::array<double, 2> exposure_gain{1.0, 1.0};   // the signal times this, per camera
  std::array<double, 2> vignetting{0.0, 0.0};      // brightness lost at the image corners
  std::array<double, 2> blur_px{0.0, 0.0};         // Gaussian defocus sigma (pixels)

  Vec2 pen_xy_m = Vec2(0.94, -0.09);           // the holder's pen axis on the table
  double pen_yaw_rad = 0.0;
  Vec3 pen_offset_m = Vec3::Zero();            // the pen's true offset in its holder (o axes)
  double pen_length_error_m = 0.0;             // the true pen is this much longer (in its felt tip)
  double pen_width_error_m = 0.0;              // ... and this much wider (body and band)

  force::BoardPlane plane;                     // Z = p1 X + p2 Y + p4 (section 3.4)
  Vec2 board_centre_xy_m = Vec2(1.07, 0.07);
  Vec2 board_size_m = Vec2(0.36, 0.24);        // along base x and y (projected)
  std::vector<Vec2> dots_xy_m;                 // the user's dots, base X, Y, in drawing order
  double dot_radius_m = 0.003;
  double ink_radius_m = 0.0012;
  double dot_grey = 0.08;                      // the dots' reflectance (black)
  double board_grey = 0.85;                    // the board's reflectance (white)

  double stiffness_n_per_m = 400.0;            // k_z of (2.46)
  double lateral_stiffness_n_per_m = 1000.0;
  double mu = 0.25;                            // kinetic
  double mu_static = 0.35;
  double stick_speed_m_s = 0.005;

  double force_noise_n = 0.5;
  double torque_noise_nm = 0.02;
  Vec3 force_bias_n = Vec3::Zero();            // sensor axes, on top of the tool's weight
  double tool_mass_kg = 1.2;                   // gripper (and JR3 cover) below the sensor

  double robot_lag_s = 0.1;                    // T_rob of (2.45)
  Joints joint_offset_rad = Joints::Zero();    // q_true - q_encoder, serial joints
  LinkErrors link_error;                       // the true arm's geometry minus the model's
  double encoder_noise_counts = 0.0;           // white noise on every reported position

  bool target_mounted = false;
  int target_cols = 9;
  int target_rows = 6;
  double target_square_m = 0.020;
  double target_border_m = 0.010;
  Pose T_g_t = Pose::Identity();

  int rate_hz = 250;
  double force_ref_n = 2.0;
  int draw_dof = 3;  // the drawing servo: 3 (the pen held vertical) or 6 (its axis on the normal)
  int force_mode = 0;  // controller.force_mode: "direct" (0) or "impedance" (1), force::ForceMode

  hal::DriveQuirks drive_quirks;               // every drive behaves so

  std::vector<FaultSpec> faults;

  // An operator at the console in simulated time (the sim board's scripted console): each line
  // is typed when the run's clock reaches t_s; the run is not paced to the wall clock.
  struct ConsoleLine {
    double t_s = 0.0;
    std::string line;
  };
  std::vector<ConsoleLine> console_script;
  static constexpr std::size_t kMaxConsoleLines = 100000;
  static constexpr std::size_t kMaxConsoleLineChars = 200;
};

// The thesis cell with every default filled in.
CellScene defaultScene();

// Parses scene JSON over the defaults. `origin` names the file in messages. On an error returns
// false and says "FILE: key.path: what was expected".
bool parseScene(const std::string& text, const std::string& origin, CellScene* out, std::string* error);
// The cross-checks parseScene() makes (dots on the board, the pen's holder beside it, principal
// points in the images), for a scene built in code.
bool validScene(const CellScene& scene, const std::string& origin, std::string* error);
// Reads a file (error when it cannot be read).
bool loadScene(const std::string& path, CellScene* out, std::string* error);
// The effective scene as JSON text (2-space indent), a valid scene file.
std::string sceneToJson(const CellScene& scene);

// Where the pen's holder stands (frame o of cell::holderOnTable) and whether it overlaps the
// board's rectangle (an error: the holder stands on the table).
Pose holderPose(const CellScene& scene);

}  // namespace vgfc::sim
