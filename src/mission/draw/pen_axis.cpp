#include "mission/draw/pen_axis.hpp"

namespace vgfc::mission::draw {

int drawDof(const DrawParams& params) { return params.get(kDraw6Dof) != 0.0 ? 6 : 3; }

PrescribedTurn penTurn(const DrawConfig& cfg, const DrawParams& params, const ToolView& tool, const Pose& t_b_g,
                       const force::BoardPlane& plane, double* angle_rad) {
  PrescribedTurn turn;
  turn.centre_from_tcp_b = tool.tip(t_b_g) - t_b_g.translation();
  const Vec3 axis = tool.penAxis(t_b_g);
  const Vec3 normal = plane.upNormal();
  double angle = axisAngle(axis, normal);
  if (drawDof(params) == 6) turn.w_b = axisRate(axis, normal, cfg.pen_axis, &angle);
  if (angle_rad != nullptr) *angle_rad = angle;
  return turn;
}

}  // namespace vgfc::mission::draw
