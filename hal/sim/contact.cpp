#include "hal/sim/contact.hpp"

#include <algorithm>

namespace vgfc::sim {

BoardContact::BoardContact(const ContactConfig& config, const force::BoardPlane& plane)
    : config_(config), plane_(plane) {}

double BoardContact::normalAt(const Vec2& c_xy, double p_z) const {
  return config_.stiffness_n_per_m * (plane_.height(c_xy.x(), c_xy.y()) - p_z);
}

void BoardContact::update(const Vec3& p_b, const Vec3& velocity_b) {
  p_ = p_b;
  const Vec2 p_xy = p_b.head<2>();
  if (!in_contact_) c_xy_ = p_xy;
  double f_n = normalAt(c_xy_, p_b.z());
  if (f_n <= 0.0 && in_contact_) {
    // The bent pen springs back when it lifts: check under the tool point too.
    c_xy_ = p_xy;
    f_n = normalAt(c_xy_, p_b.z());
  }
  if (f_n <= 0.0) {
    in_contact_ = false;
    stuck_ = true;
    c_xy_ = p_xy;
    force_.setZero();
    return;
  }
  if (!in_contact_) {
    in_contact_ = true;  // lands sticking, under the tool point
    stuck_ = true;
  }

  const double k_t = config_.lateral_stiffness_n_per_m;
  const Vec2 bend = p_xy - c_xy_;
  const double bend_n = k_t * bend.norm();
  const double kinetic_bend_m = config_.mu_kinetic * f_n / k_t;
  if (stuck_) {
    if (bend_n > config_.mu_static * f_n) {
      stuck_ = false;
      ++slips_;
      c_xy_ = p_xy - kinetic_bend_m * bend.normalized();
    }
  } else if (velocity_b.head<2>().norm() < config_.stick_speed_m_s || bend_n <= config_.mu_kinetic * f_n) {
    stuck_ = true;  // slow, or the tool turned back: the tip holds where it is
  } else {
    c_xy_ = p_xy - kinetic_bend_m * bend.normalized();
  }

  f_n = std::max(normalAt(c_xy_, p_b.z()), 0.0);
  const Vec2 drag = -k_t * (p_xy - c_xy_);
  force_ = Vec3(drag.x(), drag.y(), f_n);
}

Vec3 BoardContact::touchPoint(const Vec3& p_b, const Vec3& axis_b) const {
  const double n = axis_b.norm();
  if (!(config_.tip_radius_m > 0.0) || !(n > 0.0) || !axis_b.allFinite()) return p_b;
  return p_b + config_.tip_radius_m * (axis_b / n - plane_.upNormal());
}

void BoardContact::update(const Vec3& p_b, const Vec3& velocity_b, const Vec3& axis_b) {
  update(touchPoint(p_b, axis_b), velocity_b);
}

Vec3 BoardContact::tip() const {
  if (!in_contact_) return p_;
  return Vec3(c_xy_.x(), c_xy_.y(), plane_.height(c_xy_.x(), c_xy_.y()));
}

}  // namespace vgfc::sim
