#include "mission/draw/transfer_phase.hpp"

#include "mission/draw/arm_motion.hpp"
#include "mission/draw/camera_frames.hpp"
#include "mission/draw/contact_phase.hpp"
#include "mission/draw/feature_tracks.hpp"
#include "mission/draw/pen_axis.hpp"
#include "mission/draw/records.hpp"
#include "mission/draw/scene_survey.hpp"
#include "mission/draw/tool_view.hpp"
#include "servo/law.hpp"

namespace vgfc::mission::draw {

void TransferPhase::begin(DrawContext& c) { clock_.enter(Stage::kSettle, c.t_s); }

void TransferPhase::hoverReference(const DrawContext& c, StereoFeatures* y_r) const {
  // 6-DOF drawing: above the dot along the normal of the dots' plane: the approach comes down
  // along the estimated normal, so it lands on the dot however steep the board (a point
  // straight above it lands hover_height_m sin(tilt) up the slope). 3-DOF: the thesis' way,
  // straight above.
  const Vec3 up = drawDof(c.params) == 6 ? c.scene().prior.plane.upNormal() : Vec3(0, 0, 1);
  const Vec3 hover = c.scene().pathDot(0) + c.cfg.hover_height_m * up;
  c.tool.bandReference(c.rig, c.arm.pose(), c.tool.markTarget(c.arm.pose(), hover, 0.0), y_r);
}

void TransferPhase::step(DrawContext& c, const TickInputs& in) {
  const double t = in.t_s;
  switch (clock_.stage()) {
    case Stage::kSettle:
      if (clock_.time(t) >= c.cfg.settle_s) clock_.enter(Stage::kTipMark, t);
      return;
    case Stage::kTipMark:
      if (c.frames.freshPairSince(clock_.start()) &&
          c.tracks.acquireByPrediction(Tracked::kTipMark, c.rig, c.tool, c.arm.pose(), c.frames, c.cfg.label_gate_px,
                                       &c.records.note)) {
        StereoFeatures y_r;
        hoverReference(c, &y_r);
        c.records.reference("transfer", y_r, t);
        clock_.enter(Stage::kServo, t);
      }
      return;
    case Stage::kServo:
      servo(c, in);
      return;
  }
}

void TransferPhase::servo(DrawContext& c, const TickInputs& in) {
  const double t = in.t_s;
  c.contact.observeFreeLoad(in, c.arm.pose());
  if (!c.tracks.ok(Tracked::kTipMark)) {
    c.view.screw.setZero();
    c.tracks.feed(Tracked::kTipMark, c.rig, c.tool, c.arm.pose(), c.view.screw, t);
    c.lookFor(Tracked::kTipMark);
    return;
  }
  StereoFeatures y_r;
  hoverReference(c, &y_r);
  ServoLawConfig sc;
  sc.dof = ServoDof::k3;
  sc.gain_per_s = c.params.get(kGraspGain);
  sc.max_speed_m_s = c.cfg.transfer_max_speed_m_s;
  // 6-DOF drawing: the pen turns about its tip onto the normal of the dots' plane meanwhile.
  double axis_err_rad = 0.0;
  sc.turn = penTurn(c.cfg, c.params, c.tool, c.arm.pose(), c.scene().prior.plane, &axis_err_rad);
  const bool turning = drawDof(c.params) == 6;
  ServoOutput so;
  if (!c.servo(Tracked::kTipMark, y_r, sc, "transfer", &so)) return;  // J^3_v, (2.24)-(2.25)
  // The tip's own motion (the screw's translation is the TCP's, which the turn moves too).
  const Vec3 v_tip = so.screw.head<3>() + so.screw.tail<3>().cross(sc.turn.centre_from_tcp_b);
  const bool aligned = !turning || axis_err_rad < c.cfg.converge_rad;
  if (clock_.converged(v_tip.norm() / sc.gain_per_s < c.cfg.converge_m && aligned, t, c.cfg.converge_hold_s))
    c.machine.next(t);
}

}  // namespace vgfc::mission::draw
