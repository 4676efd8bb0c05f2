// The pen-on-board environment of (2.46) for the simulated cell and the force tests.
//
// The tool point P is the tip of the undeformed pen (what the kinematics reports). The pen tip C
// touches the board Z = p1 X + p2 Y + p4 (force/plane.hpp); while it does, the spring of (2.46)
// (pen spring plus board, along base z, stiffness k_z) carries the normal force
//     F = k_z (Z_board(C) - P_z)   when positive, else no contact,
// and the pen's bending (a lateral spring k_t between P and C) drags the tip across the board
// against Coulomb friction: the tip sticks until the lateral force exceeds mu_s F, then slides
// with the force mu_k F (mu_k < mu_s). A sliding tip sticks again when the tool moves slower than
// stick_speed, so at low speed it alternates (stick-slip: a sawtooth of friction, and a step in
// F wherever the board is tilted along the motion, Figure 3.14 at t = 16 s), at higher speed
// it slides smoothly. The tip is massless (quasi-static); the lateral motion is treated in the
// XY projection (error of order tilt^2).
//
// A tilted pen: the felt tip is a sphere of radius r that ends the pen at P along its axis a
// (from the tip to the cap), its centre at P + r a. It touches the board at its point furthest
// down the board's up normal n, P + r (a - n), which is P only for a pen on the normal: a pen
// held vertical on a board tilted by phi touches r sin(phi) up the slope from its axis, and
// r (1 - cos(phi)) higher than P (update() with the axis). That point stands in for P above.
// The force stays the thesis' spring along base z (2.46) with the drag in the XY projection:
// the force loop measures and regulates the base-z force (src/force).
#pragma once

#include "force/plane.hpp"
#include "math/types.hpp"

namespace vgfc::sim {

struct ContactConfig {
  double stiffness_n_per_m = 400.0;          // k_z of (2.46)
  double lateral_stiffness_n_per_m = 1000.0; // k_t, the pen's bending
  double mu_static = 0.35;
  double mu_kinetic = 0.25;
  double stick_speed_m_s = 0.005;
  double tip_radius_m = 0.0;  // the tip's sphere (0: a point tip)
};

class BoardContact {
 public:
  BoardContact(const ContactConfig& config, const force::BoardPlane& plane);

  // A second board (or a moved one): takes effect at the next update.
  void setPlane(const force::BoardPlane& plane) { plane_ = plane; }
  const force::BoardPlane& plane() const { return plane_; }
  const ContactConfig& config() const { return config_; }

  // The state for the tool point at p_b (base) moving at velocity_b: a point tip, or the pen on
  // the board's normal.
  void update(const Vec3& p_b, const Vec3& velocity_b);
  // The same for the pen's axis axis_b (tip to cap): the tip's sphere touches at touchPoint().
  void update(const Vec3& p_b, const Vec3& velocity_b, const Vec3& axis_b);
  // The point of the tip's sphere (config.tip_radius_m) furthest down the board's normal.
  Vec3 touchPoint(const Vec3& p_b, const Vec3& axis_b) const;

  // The force of the environment on the tool, base axes (N): the friction drag in x, y and the
  // normal force F in +z.
  const Vec3& forceOnTool() const { return force_; }
  double normalForce() const { return force_.z(); }
  bool inContact() const { return in_contact_; }
  bool sticking() const { return in_contact_ && stuck_; }
  // The visible pen tip: the contact point on the board, or the tool point in free space.
  Vec3 tip() const;
  // Slip events (stick to slide transitions) since construction.
  long slipCount() const { return slips_; }

 private:
  double normalAt(const Vec2& c_xy, double p_z) const;

  ContactConfig config_;
  force::BoardPlane plane_;
  bool in_contact_ = false;
  bool stuck_ = true;
  Vec2 c_xy_ = Vec2::Zero();
  Vec3 p_ = Vec3::Zero();
  Vec3 force_ = Vec3::Zero();
  long slips_ = 0;
};

}  // namespace vgfc::sim
