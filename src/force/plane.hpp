// The board plane of (2.21): Z = p1 X + p2 Y + p4 in base coordinates, p_hat = (p1, p2, -1, p4).
// A board is seen from above (base z up); the pen presses down on it.
#pragma once

#include <cmath>

#include "math/types.hpp"

namespace vgfc::force {

struct BoardPlane {
  double p1 = 0.0;
  double p2 = 0.0;
  double p4 = 0.0;

  double height(double x, double y) const { return p1 * x + p2 * y + p4; }
  double height(const Vec3& x_b) const { return height(x_b.x(), x_b.y()); }
  // The unit normal pointing up, away from the board: (-p1, -p2, 1) / |.|.
  Vec3 upNormal() const { return Vec3(-p1, -p2, 1.0).normalized(); }
  // The tilt of the board from horizontal (rad).
  double tilt() const { return std::atan(std::hypot(p1, p2)); }
  // Signed distance of a point above the board along the normal (m, positive above).
  double distanceAbove(const Vec3& x_b) const { return (x_b.z() - height(x_b)) * upNormal().z(); }
  bool finite() const { return std::isfinite(p1) && std::isfinite(p2) && std::isfinite(p4); }
};

// The angle between the normals of two planes (rad): the slope error of an estimate.
inline double slopeAngleBetween(const BoardPlane& a, const BoardPlane& b) {
  const double c = a.upNormal().dot(b.upNormal());
  const double s = a.upNormal().cross(b.upNormal()).norm();
  return std::atan2(s, c);
}

}  // namespace vgfc::force
