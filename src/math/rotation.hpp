// Rotations: skew matrix, angle-axis both ways, projection onto SO(3), Euler angles as the
// thesis prints them. All fixed-size, no allocation.
#pragma once

#include "math/types.hpp"

namespace vgfc {

// S(t) of (2.17): S(t) x = t × x.
Mat3 skew(const Vec3& t);
// The inverse of skew(): the vector of the skew-symmetric part of M.
Vec3 vee(const Mat3& m);

// Rotation of angle |k| about k / |k| (thesis 2.26-2.27, Rodrigues); a series near k = 0.
Mat3 rotationFromAngleAxis(const Vec3& k);
// The smallest rotation taking the direction of a to the direction of b (a, b non-zero); for
// opposite directions, a half turn about an axis normal to a.
Mat3 rotationBetween(const Vec3& a, const Vec3& b);
// The angle-axis vector theta * axis of R, theta in [0, pi]; stable near 0 and near pi
// (where the axis comes from the symmetric part of R, its sign from the antisymmetric part).
Vec3 angleAxisFromRotation(const Mat3& r);
// The angle of R, in [0, pi], accurate at every angle.
double rotationAngle(const Mat3& r);

// The rotation nearest M in the Frobenius norm: U V^T of M's SVD (section 2.2), with the sign
// of the last singular direction flipped if that is needed for det = +1.
Mat3 projectToRotation(const Mat3& m);

// Euler angles (theta_x, theta_y, theta_z) with R = Rz(theta_z) Ry(theta_y) Rx(theta_x): the
// convention that reproduces the thesis' Tables 3.3 and 3.4 from its matrices T_b^{c1} and
// T_{c2}^{c1}. theta_y in [-pi/2, pi/2]; at gimbal lock theta_x is set to 0.
Vec3 eulerXYZFromRotation(const Mat3& r);
Mat3 rotationFromEulerXYZ(const Vec3& angles);

}  // namespace vgfc
