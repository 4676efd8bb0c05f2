// The drawing controller of thesis 2.4: contact acquisition, force control with vision
// feed-forward (2.47-2.49) and the on-line plane estimate (2.50-2.51), one step per tick.
//
// Phases:
//   idle      -> zero velocity.
//   tare      -> hold still, free of contact, while the force offset is averaged (tare_s).
//   approach  -> move toward the board along the estimated normal: fast while the board is
//                surely far (height above the estimated plane beyond guard_m + 3 sigma of the
//                estimate), then at contact_speed; the constrained vision motion (X', Y') with
//                its feed-forward continues, and while the pen is surely free every sample
//                refines the tare. Contact is declared by a CUSUM test on the force
//                (ContactDetector), robust to 0.5 N noise.
//   contact   -> the combined law (2.49) with the force law saturated at contact_speed toward
//                the board, so the command is continuous at the hand-over: no force spike. The
//                plane estimator takes a (2.50) row and a (2.51) row per tick, the stiffness
//                estimator a row (with estimate_stiffness, the first touch-down after a plane
//                reset steps F_r up and down by half until the estimate is usable: a probe that
//                moves the pen +- F_r / 2 k_z); the gain K_F follows the estimated k_z and the
//                identified robot lag, the contact speed the stiffest k_z the estimate admits.
//   lost      -> the force only says Z <= Z0 (section 2.4), so return to the board using the
//                vision: the pen's height above the board is the normal component of the
//                unconstrained displacement toward the next dot, approached like the approach.
//   fault     -> a non-finite wrench or input, a saturated sensor or a force beyond the limit:
//                latched, and every step returns the fault with a zero velocity that must not be
//                sent (status != kOk) until clearFault().
// Inputs come from the servo (src/servo) as vectors, so this module does not compute Jacobians.
// No allocation after construction; bounded work per step.
#pragma once

#include "base/named_enum.hpp"
#include "force/force_law.hpp"
#include "force/force_signal.hpp"
#include "force/impedance.hpp"
#include "force/plane_estimator.hpp"
#include "force/stiffness_estimator.hpp"
#include "math/types.hpp"

namespace vgfc::force {

// The law in contact: the direct force law (2.47) or a target impedance in admittance form
// around the vision trajectory (force/impedance.hpp); both with the feed-forward (2.48-2.49).
#define VGFC_FORCE_FORCE_MODE(X) \
  X(kDirect, "direct")           \
  X(kImpedance, "impedance")
VGFC_NAMED_ENUM(ForceMode, int, VGFC_FORCE_FORCE_MODE)

struct ForceSettings {
  ForceMode mode = ForceMode::kDirect;
  double period_s = 0.004;                // control period h (250 Hz)
  double force_ref_n = 2.0;               // F_r
  double gain_m_per_n_s = 0.00625;        // K_F of (2.47) at the nominal k_z and robot_lag_s:
                                          //   K_F k_z T_rob = 1/4 (docs/force-control.md)
  double stiffness_n_per_m = 400.0;       // nominal k_z of (2.46)
  double robot_lag_s = 0.1;               // T_rob of (2.45) the gain was designed for
  double max_loop_gain_per_s = 0.0;       // limit on K_F k_z as the gain follows k_z and T_rob (0: none)
  bool estimate_stiffness = false;        // on-line k_z (StiffnessEstimator; the draw mission's
                                          //   default): the gain and the contact speed follow it
  double stiffness_probe_fraction = 0.5;  // with it: after the first touch-down F_r steps by
  double stiffness_probe_period_s = 2.0;  //   +- this fraction, a square wave of this period,
  double stiffness_probe_max_s = 6.0;     //   until the estimate is usable (whole periods, at
  double stiffness_probe_settle_s = 0.5;  //   most max), then settle_s (at least 10 T_rob) at F_r:
                                          //   the excitation the estimate needs, whatever the gain
  double contact_speed_m_s = 0.01;        // toward the board wherever contact may come, at most
  double contact_coast_fraction = 0.75;   //   this fraction of F_r / (k_z T_rob): the robot's lag
                                          //   carries the pen v T_rob on after a stop (docs)
  double approach_speed_m_s = 0.05;       // toward the board while it is surely far
  double approach_gain_per_s = 4.0;       // approach speed per metre of height beyond the guard
  double release_speed_m_s = 0.02;        // the force law's limit away from the board
  double guard_m = 0.005;                 // band above the board (+ 3 sigma) entered at contact speed
  double max_speed_m_s = 0.25;            // limit on the whole command
  double vision_height_sigma_m = 0.002;   // uncertainty of the vision's height, for the guard when lost
  double vision_noise_m = 0.001;          // random noise of the vision's tip-to-dot vector (2.51 rows)
  bool vision_feed_forward = true;        // (2.48); off gives force control alone along z
  double plane_rows_band = 0.3;           // (2.50) rows while |F - F_r| < band F_r
  ForceSignalSettings signal;
  ContactDetectorSettings detector;
  PlaneEstimatorSettings plane;
  StiffnessSettings stiffness;
  ImpedanceSettings impedance;            // with mode kImpedance
};

// Checks every setting; on failure names the key in *bad_key and returns false. Init only.
bool checkForceSettings(const ForceSettings& s, const char** bad_key);

#define VGFC_FORCE_CONTACT_PHASE(X) \
  X(kIdle, "idle")                  \
  X(kTare, "tare")                  \
  X(kApproach, "approach")          \
  X(kContact, "contact")            \
  X(kLost, "lost")                  \
  X(kFault, "fault")
VGFC_NAMED_ENUM(ContactPhase, int, VGFC_FORCE_CONTACT_PHASE)
#define VGFC_FORCE_FORCE_STATUS(X)                          \
  X(kOk, "ok")                                              \
  X(kNonFiniteWrench, "non-finite wrench")                  \
  X(kSensorSaturated, "force sensor saturated")             \
  X(kForceLimit, "force beyond the limit")                  \
  X(kNonFiniteInput, "non-finite position or vision input") \
  X(kNonFiniteCommand, "non-finite command")
VGFC_NAMED_ENUM(ForceStatus, int, VGFC_FORCE_FORCE_STATUS)

struct ForceInput {
  WrenchSample wrench;                 // force on the tool, base axes, saturation flag
  Vec3 tool_b = Vec3::Zero();          // tool point (undeformed pen tip) from the kinematics
  bool vision_valid = false;
  Vec2 vision_xy_dot = Vec2::Zero();   // (X', Y') = K_v [J^3_v,c]^+ (y_r - y), (2.23-2.25)
  Vec3 vision_offset_b = Vec3::Zero(); // [J^3_v]^+ (y_r - y), unconstrained (2.51): the tip-to-dot
                                       // displacement the vision sees (m, base axes, linearised)
};

struct ForceCommand {
  Vec3 velocity_b = Vec3::Zero();      // tool-point velocity, base axes (the screw's v; w = 0)
  ForceStatus status = ForceStatus::kOk;
  ContactPhase phase = ContactPhase::kIdle;
  bool ok() const { return status == ForceStatus::kOk; }
};

class ForceController {
 public:
  explicit ForceController(const ForceSettings& settings);

  // The plane estimate's starting point (e.g. planePriorFromPoints of the board dots).
  void resetPlane(const PlanePrior& prior);
  void startApproach();   // tare, then approach and draw
  void stop();            // idle
  void clearFault();      // fault -> idle
  void setGain(double gain_m_per_n_s) { s_.gain_m_per_n_s = gain_m_per_n_s; }
  // The robot's lag as identified (robot/lag_estimator): the gain follows it.
  void setRobotLag(double lag_s);
  // K_F in use: the design's K_F k_z T_rob held as k_z and T_rob are learnt, within
  // max_loop_gain_per_s.
  double gain() const;
  // The speed toward the board where contact may come: the stiffest contact the stiffness
  // estimate admits reaches at most contact_coast_fraction F_r while the robot's lag stops it.
  double contactSpeed() const;
  // The force law's limit toward the board in contact: contactSpeed(), raised (up to
  // approach_speed_m_s) once the estimate shows a contact softer than the nominal, to the
  // nominal's force rate.
  double pushLimit() const;
  // The touch-down's stiffness probe (the stepped F_r, then its settling) is under way.
  // k_z the gain is designed for: the nominal while the estimate admits it, then the estimate.
  double gainStiffness() const;
  bool probing() const { return probe_raised_ || probe_settle_left_ > 0; }
  double robotLag() const { return lag_s_; }
  void setForceReference(double force_ref_n) { s_.force_ref_n = force_ref_n; }

  ForceCommand step(const ForceInput& in);

  ContactPhase phase() const { return phase_; }
  ForceStatus fault() const { return fault_; }
  const ForceReading& reading() const { return signal_.last(); }
  const PlaneEstimator& planeEstimator() const { return plane_; }
  BoardPlane plane() const { return plane_.plane(); }
  double stiffness() const;
  const StiffnessEstimator& stiffnessEstimator() const { return stiffness_; }
  const ForceSettings& settings() const { return s_; }
  long contactLosses() const { return losses_; }

 private:
  ForceCommand faultCommand(ForceStatus status);
  Vec3 tangentialMotion(const ForceInput& in) const;
  double approachSpeed(double height_m, double height_sigma_m) const;
  Vec3 approachVelocity(const ForceInput& in) const;
  Vec3 returnVelocity(const ForceInput& in) const;
  Vec3 contactVelocity(const ForceInput& in);
  double probeReference();
  void startImpedance(const ForceInput& in);
  double impedanceNormalVelocity(const ForceInput& in, double force_ref_n);
  double impedanceDepth(double force_ref_n, const BoardPlane& plane) const;
  double coastSafeSpeed() const;
  void updateEstimates(const ForceInput& in);

  ForceSettings s_;
  ForceSignal signal_;
  ContactDetector detector_;
  PlaneEstimator plane_;
  StiffnessEstimator stiffness_;
  ContactPhase phase_ = ContactPhase::kIdle;
  ForceStatus fault_ = ForceStatus::kOk;
  long losses_ = 0;
  double lag_s_;
  long plane_resets_seen_ = 0;
  double rows_stiffness_ = 0.0;  // the k_z the plane's contact rows carry (0: none yet)
  HeldContactRows held_rows_;    // the probe's rows, waiting for k_z
  int probe_period_ticks_, probe_max_ticks_, probe_settle_ticks_;
  int probe_tick_ = 0;
  int probe_settle_left_ = 0;
  bool probe_raised_ = false;
  bool probed_ = false;
  Vec3 last_velocity_b_ = Vec3::Zero();  // the last command sent (the set-point's rate)
  // Impedance mode: the target's state, the k_z and T_rob it was designed for, and the plane
  // and the depth of the reference path at the last tick (their changes move the reference).
  ImpedanceFilter impedance_;
  double impedance_k_ = 0.0, impedance_lag_ = 0.0;
  BoardPlane impedance_plane_;
  double impedance_depth_ = 0.0;
  bool impedance_active_ = false;  // since this contact's onset (after the probe)
};

}  // namespace vgfc::force
