// Contact and drawing (docs/mission.md, Approach and draw; 2.21-2.23, 2.47-2.51, 3.3-3.4): the
// force controller (force/force_controller) runs from the approach on, with the force in base
// axes relative to the free load averaged during the transfer, and the vision of the pen's
// band gives it the constrained servo's in-plane motion (2.49) and the unconstrained offset
// toward the full target (2.51).
//   ContactControl  the force controller, the free load and one force step toward a dot
//   ApproachPhase   tare in free space, then down along the estimated normal to contact
//   DrawingPhase    dot to dot in contact; after the last dot: retract
// No allocation after start() (the controller is built there, before the first step, in place).
#pragma once

#include <cstdint>
#include <optional>

#include "force/force_controller.hpp"
#include "mission/draw/phase_context.hpp"
#include "mission/mission.hpp"

namespace vgfc::mission::draw {

class ContactControl {
 public:
  // Init: the force gain for the loop's rate (force/gain_design: design-time, allocates) into
  // *settings; false (*bad_key) if the settings are not usable.
  bool design(force::ForceSettings* settings, double rate_hz, const char** bad_key);
  // A new run at the tick period dt_s: the controller at force_ref_n, no free load yet.
  void start(const DrawConfig& config, double force_ref_n, double dt_s);

  // The load of the free pen (the tool's weight, the sensor's bias), averaged over 0.5 s.
  void observeFreeLoad(const TickInputs& in, const Pose& t_b_g);
  // The approach begins: the plane estimate from its prior (2.50), then the tare.
  void beginApproach(const force::PlanePrior& prior);
  // The pen leaves the board: the controller idles.
  void stop();

  // One tick of the force law toward target_dot (base) with the band's vision while it is
  // tracked and the phase is not on hold: the screw sent, the tracks fed, the plane sampled.
  // *at_dot once the in-plane motion the image error asks for is shorter than dot_reached_m.
  // False if the phase gave up (a force fault, the arm refusing the screw).
  bool step(DrawContext& c, const TickInputs& in, const Vec3& target_dot, bool* at_dot);

  bool running() const { return force_.has_value(); }  // from the first start()
  const force::ForceController& controller() const { return *force_; }
  double designedGain() const { return designed_gain_; }
  // The robot's lag as identified (ArmMotion): the force law's gain and contact speed follow it.
  void setRobotLag(double lag_s) { force_->setRobotLag(lag_s); }

 private:
  std::optional<force::ForceController> force_;
  double designed_rate_hz_ = 0.0;
  double designed_gain_ = 0.0;
  double draw_speed_cap_m_s_ = 1.0;  // the pen's speed along a line: draw_step_m per tick
  Vec3 free_load_b_ = Vec3::Zero();
  bool free_load_seen_ = false;
};

class ApproachPhase {
 public:
  enum class Stage : std::uint8_t { kTare, kDescend };

  void begin(DrawContext& c);
  void step(DrawContext& c, const TickInputs& in);
  Stage stage() const { return clock_.stage(); }

 private:
  StageClock<Stage> clock_;
};

class DrawingPhase {
 public:
  // A new run: no segment drawn.
  void reset() { segment_ = 0; }
  void begin(DrawContext& c);
  void step(DrawContext& c, const TickInputs& in);
  // The index into the path of the dot being drawn to (0 before the draw phase).
  int segment() const { return segment_; }

 private:
  int segment_ = 0;
};

}  // namespace vgfc::mission::draw
