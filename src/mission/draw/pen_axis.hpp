// The pen's axis in the drawing (docs/mission.md, 6-DOF drawing): with DRAW_6DOF (the scene's
// controller.draw_dof: 6) the transfer turns the pen about its tip onto the normal of the
// triangulated dots' plane (the plane estimate's prior), and the approach and the draw keep it
// on the normal of the estimate (2.50-2.51) as it converges: servo/law's axis task
// (axisRate(), K_a and the rate limit of DrawConfig::pen_axis) beside the image task, which
// takes the turn's image motion out (PrescribedTurn). Without it the turn is zero: the 3-DOF
// servo of the thesis, the orientation held. The trajectory keeps the joints within their
// limits (a turn the arm cannot follow is refused like any screw). No allocation.
#pragma once

#include "force/plane.hpp"
#include "math/types.hpp"
#include "mission/draw/draw_config.hpp"
#include "mission/draw/tool_view.hpp"
#include "servo/law.hpp"

namespace vgfc::mission::draw {

// 6 with DRAW_6DOF set, else 3 (read every tick, as the gains are).
int drawDof(const DrawParams& params);

// This tick's turn of the pen for the gripper at t_b_g: about the (undeformed) tip, toward the
// board's up normal (the pen's axis points from the tip to the cap). Zero in 3-DOF drawing.
// *angle_rad (if given): the angle between the pen's model axis and the normal, either way.
PrescribedTurn penTurn(const DrawConfig& cfg, const DrawParams& params, const ToolView& tool, const Pose& t_b_g,
                       const force::BoardPlane& plane, double* angle_rad = nullptr);

}  // namespace vgfc::mission::draw
