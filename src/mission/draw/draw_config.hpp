// The draw mission's settings (docs/mission.md): the fixed ones (DrawConfig, read at init) and
// the run-time parameters of the ParamTable (kDrawParams), with the models' sizes and the grey
// levels its searches use.
#pragma once

#include "base/params.hpp"
#include "force/force_controller.hpp"
#include "math/types.hpp"
#include "mission/draw/board_dots.hpp"
#include "mission/draw/phases.hpp"
#include "servo/law.hpp"
#include "vision/acquire.hpp"
#include "vision/tracker.hpp"

namespace vgfc::mission::draw {

constexpr int kGripperFeatures = 4;  // tracker features 0..3 of each camera: the gripper's dots
constexpr int kTipFeature = 4;       // tracker feature 4: the pen's tip mark
constexpr int kHolderMarks = 4;
// Grey levels: dark means below. The whole-frame search for the holder's marks and the board's
// dots (before any ink) must stay clear of the background beyond the table (about 92) and its
// noise; a window around a known mark or dot only of the table (108) and the ink (about 100).
constexpr int kScanThreshold = 75;
constexpr int kDarkThreshold = 90;
constexpr int kBandThreshold = 80;  // the pen's black band (20-30) over the table, board or ink
constexpr double kBandSliverPx = 0.0;  // a band face narrower than this (+1 px) in the image fades out

// The mission's fixed settings (the run-time ones are parameters: kDrawParams).
struct DrawConfig {
  // Where the arm waits while the scene is acquired: behind the work area as the cameras see
  // it (nothing there can hide a dot at X >= 0.88 m), the tool pointing down.
  Vec3 park_b = Vec3(0.78, 0.0, 1.34);
  double joint_speed_fraction = 0.25;  // of each joint's limit, joint moves
  double settle_s = 0.6;               // after a move, before images count
  int scene_frames = 10;               // frames per camera averaged for the marks and dots
  double scene_gate_px = 1.5;          // a mark or dot from one frame to the next
  double holder_fit_max_px = 1.5;      // the marks' RMS reprojection error about an upright holder
  double label_gate_px = 6.0;          // predicted gripper dots / tip mark to blobs
  int min_board_dots = 2;
  double scene_timeout_s = 1.5;        // the whole-frame search for the holder and the dots gives up
  ExclusionDisc holder_exclusion{Vec2::Zero(), 0.07};  // around the pen's axis
  BoardDotParams board;
  AcquireParams acquire;
  // The Kalman tracks (2.34-2.39): of the gripper's dots, and of the pen's band.
  TrackerConfig dot_tracking;
  TrackerConfig band_tracking;
  // The servo start: above the holder, offset so that the grasp servo has a way to go.
  Vec3 ready_offset_b = Vec3(0.04, 0.05, 0.0);
  double ready_yaw_offset_rad = 0.25;
  double view_margin_px = 20.0;        // every gripper dot this far inside both images
  // Grasp.
  double pregrasp_height_m = 0.06;     // above the grasp, within the holder's marked plane
  double grasp_max_speed_m_s = 0.08;
  double grasp_max_rate_rad_s = 0.4;
  double converge_m = 0.001;           // a servo target is reached when the law asks for less
  double converge_rad = 0.005;         //   motion than this (|J^+ (y_r - y)|) ...
  double converge_hold_s = 0.3;        // ... for this long
  double reacquire_gate_px = 4.0;      // a lost feature found again within this of its prediction
  double close_wait_s = 0.5;
  // Lift, transfer, approach, retract.
  double lift_height_m = 0.07;         // the pen stands 20 mm deep in its holder
  double cartesian_speed_m_s = 0.04;
  double hover_height_m = 0.03;        // the pen tip above the first dot after the transfer
  double transfer_gain_per_s = 2.0;
  double transfer_max_speed_m_s = 0.08;
  AxisLaw pen_axis;                    // 6-DOF drawing: the pen's axis onto the normal (pen_axis)
  double retract_height_m = 0.05;
  double home_speed_m_s = 0.15;
  // Draw.
  double draw_step_m = 0.00135;        // the pen's speed along a line: at most this per tick
  double contact_step_m = 0.0004;      // and toward the board where contact may come
  double dot_reached_m = 0.0007;       // the next dot once the vision's in-plane offset is this short
  double prior_sigma_z_m = 0.002;      // height error of a triangulated dot (the plane's prior)
  force::ForceSettings force;          // period_s and the gain follow the loop's rate
  // Model: the tip mark in g and the tip (undeformed) in g, from cell/thesis_cell.
  Vec3 tip_mark_g = Vec3::Zero();
  Vec3 tip_g = Vec3::Zero();
  Pose pen_in_gripper = Pose::Identity();
  PhaseLimits limits;
};
DrawConfig defaultDrawConfig();

// Run-time parameters (ParamTable). FORCE_REF_N is set from the scene's
// controller.force_ref_n, FORCE_MODE (force::ForceMode, boot only) from its controller.force_mode
// (docs/simulator.md).
enum DrawParam : int { kForceRef, kDrawSpeed, kDrawGain, kGraspGain, kHoldTimeout, kDraw6Dof, kForceMode, kDrawParamCount };
extern const ParamDef kDrawParams[kDrawParamCount];

// The mission's parameters in the firmware's table.
class DrawParams {
 public:
  // Init: registers them (once; a second init finds them). False if the table refuses.
  bool attach(ParamTable* table);
  double get(DrawParam p) const { return table_->get(base_ + p); }

 private:
  ParamTable* table_ = nullptr;  // the firmware's, outliving the mission
  int base_ = -1;
};

}  // namespace vgfc::mission::draw
