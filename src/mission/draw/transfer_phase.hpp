// The transfer phase (docs/mission.md, Lift and transfer), after the lift: the pen's band found
// where the kinematics and the band model put it (its track starts), then the 3-DOF servo of
// the band (J^3_v of 2.24-2.25, the orientation held) to where it is with the tip
// DrawConfig::hover_height_m above the first dot (in 6-DOF drawing along the dots' plane's
// normal), until the law asks for less than converge_m
// of motion. In 6-DOF drawing (pen_axis) the pen turns about its tip onto the normal of the
// dots' plane meanwhile, the band's servo taking the turn's image motion out, and the phase
// also waits for the axis to be within converge_rad of it. While the pen hangs there the load on the sensor is averaged: the free load of
// the force step (contact_phase).
#pragma once

#include <cstdint>

#include "mission/draw/phase_context.hpp"
#include "mission/mission.hpp"

namespace vgfc::mission::draw {

class TransferPhase {
 public:
  enum class Stage : std::uint8_t { kSettle, kTipMark, kServo };

  void begin(DrawContext& c);
  void step(DrawContext& c, const TickInputs& in);
  Stage stage() const { return clock_.stage(); }

 private:
  void servo(DrawContext& c, const TickInputs& in);
  // The band's reference y_r: where it is with the tip hover_height_m above the first dot
  // (in 6-DOF drawing along the normal of the dots' plane).
  void hoverReference(const DrawContext& c, StereoFeatures* y_r) const;

  StageClock<Stage> clock_;
};

}  // namespace vgfc::mission::draw
